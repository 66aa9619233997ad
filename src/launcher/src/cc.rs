//! Compiling a C program: the one place that runs the C compiler.

use std::path::Path;
use std::process::Command;

/// The package that provides what `-lLIB` links against, for the error message.
fn package_of(lib: &str) -> Option<&'static str> {
    match lib {
        "OSMesa" => Some("libosmesa6-dev"),
        "GLU" => Some("libglu1-mesa-dev"),
        "glut" => Some("freeglut3-dev"),
        "GL" => Some("libgl-dev"),
        _ => None,
    }
}

/// Compiles the C file `src` into the program `out` with `$CC` (default `cc`), the compiler
/// `flags` (such as `-O2`) and the libraries `libs` (names without `-l`, linked in that
/// order).
///
/// The program is written under a name private to this process in `out`'s folder and then
/// renamed into place, so parallel builds of the same program (tests run in several
/// processes) never run a half-written file. Errors are one line: the compiler's first error
/// and the packages the libraries come from.
pub fn compile_c(src: &Path, out: &Path, flags: &[&str], libs: &[&str]) -> Result<(), String> {
    let cc = std::env::var("CC").ok().filter(|c| !c.is_empty()).unwrap_or_else(|| "cc".into());
    let name = out.file_name().ok_or_else(|| format!("{}: not a file name", out.display()))?;
    let tmp = out.with_file_name(format!(".{}.{}.tmp", name.to_string_lossy(), std::process::id()));
    let o = Command::new(&cc)
        .args(flags)
        .arg("-o")
        .arg(&tmp)
        .arg(src)
        .args(libs.iter().map(|l| format!("-l{l}")))
        .output()
        .map_err(|e| format!("cannot run the C compiler '{cc}' (apt-get install gcc, or set CC): {e}"))?;
    if !o.status.success() {
        let _ = std::fs::remove_file(&tmp);
        let stderr = String::from_utf8_lossy(&o.stderr);
        let first = stderr
            .lines()
            .find(|l| l.contains("error"))
            .or_else(|| stderr.lines().find(|l| !l.trim().is_empty()))
            .unwrap_or("no message")
            .trim();
        let packages: Vec<&str> = libs.iter().filter_map(|l| package_of(l)).collect();
        let needs = if packages.is_empty() { String::new() } else { format!(" (needs {})", packages.join(", ")) };
        return Err(format!("compiling {} failed{needs}: {first}", src.display()));
    }
    std::fs::rename(&tmp, out).map_err(|e| format!("{}: {e}", out.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_program_is_built_and_runs() {
        let dir = tempfile::tempdir().unwrap();
        let src = dir.path().join("seven.c");
        std::fs::write(&src, "#include <math.h>\nint main(void) { return (int)sqrt(49.0); }\n").unwrap();
        let bin = dir.path().join("seven");
        compile_c(&src, &bin, &["-O1"], &["m"]).unwrap();
        let st = Command::new(&bin).status().unwrap();
        assert_eq!(st.code(), Some(7));
        // Only the program is left: the private name was renamed into place.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    #[test]
    fn a_compile_error_is_one_line_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let src = dir.path().join("bad.c");
        std::fs::write(&src, "int main(void) { return undeclared; }\n").unwrap();
        let e = compile_c(&src, &dir.path().join("bad"), &[], &["OSMesa"]).unwrap_err();
        assert!(!e.contains('\n'), "{e}");
        assert!(e.contains("bad.c") && e.contains("libosmesa6-dev") && e.contains("undeclared"), "{e}");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1, "no half-built file left");
    }
}
