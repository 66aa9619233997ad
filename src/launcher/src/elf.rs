//! Which shim a program needs: the one of its ELF class. Many legacy GL programs are 32-bit;
//! the dynamic loader refuses (with an error line) a preload library of the other class, so
//! the launcher preloads the shim built for the program's class, as MangoHud and VirtualGL
//! ship one per class.

use std::io::Read;
use std::path::{Path, PathBuf};

/// The ELF class of a file: Some(32) or Some(64); None when it is not an ELF file (a script).
pub fn class(path: &Path) -> Option<u32> {
    let mut head = [0u8; 5];
    std::fs::File::open(path).ok()?.read_exact(&mut head).ok()?;
    match head {
        [0x7f, b'E', b'L', b'F', 1] => Some(32),
        [0x7f, b'E', b'L', b'F', 2] => Some(64),
        _ => None,
    }
}

/// The file a command name runs: itself when it has a slash, else the first executable of
/// that name on PATH.
pub fn resolve(prog: &str) -> Option<PathBuf> {
    use std::os::unix::fs::PermissionsExt;
    if prog.contains('/') {
        return Some(PathBuf::from(prog));
    }
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(prog))
        .find(|p| std::fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0))
}

/// The 32-bit shim beside the launcher: `CELGL_SHIM32`, else `lib32/libcelgl_shim.so` beside
/// the `celgl` binary (an installed layout), else cargo's
/// `target/i686-unknown-linux-gnu/release/libcelgl_shim.so` (the launcher in target/release).
pub fn shim32_candidates(exe: &Path) -> Vec<PathBuf> {
    if let Some(p) = std::env::var_os("CELGL_SHIM32") {
        return vec![PathBuf::from(p)];
    }
    let dir = exe.parent().unwrap_or(Path::new("."));
    let mut v = vec![dir.join("lib32/libcelgl_shim.so")];
    if let Some(target) = dir.parent() {
        v.push(target.join("i686-unknown-linux-gnu/release/libcelgl_shim.so"));
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn class_reads_the_elf_header() {
        let exe = std::env::current_exe().unwrap();
        assert_eq!(class(&exe), Some(if cfg!(target_pointer_width = "64") { 64 } else { 32 }));
        let dir = tempfile::tempdir().unwrap();
        let script = dir.path().join("s");
        std::fs::write(&script, "#!/bin/sh\n").unwrap();
        assert_eq!(class(&script), None);
        let mut elf32 = vec![0x7f, b'E', b'L', b'F', 1];
        elf32.extend([0; 20]);
        std::fs::write(&script, &elf32).unwrap();
        assert_eq!(class(&script), Some(32));
        std::fs::write(&script, b"\x7fEL").unwrap();
        assert_eq!(class(&script), None, "too short");
        assert_eq!(class(&dir.path().join("missing")), None);
    }

    #[test]
    fn resolve_searches_path_only_without_a_slash() {
        assert_eq!(resolve("./x"), Some(PathBuf::from("./x")));
        let sh = resolve("sh").expect("sh on PATH");
        assert!(sh.is_absolute() && sh.ends_with("sh"), "{}", sh.display());
        assert_eq!(resolve("celgl-no-such-program-here"), None);
    }
}
