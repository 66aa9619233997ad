//! Every GL, GLX, EGL and OSMesa function the built libcelgl_shim.so exports is also what the
//! shim hands out for that name at run time: through the GetProcAddress wrappers (GL
//! functions) or the dlsym hook (window-system functions too). A hook missing from those
//! tables would silently bypass celgl for programs that fetch pointers (GLEW, glad, SDL).

use std::path::PathBuf;

/// The library cargo built for this test: target/<profile>/deps/libcelgl_shim.so, beside the
/// test executable (`cargo test` does not always copy it up to target/<profile>/).
fn shim_library() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    [deps.join("libcelgl_shim.so"), deps.parent().unwrap().join("libcelgl_shim.so")]
        .into_iter()
        .find(|l| l.exists())
        .expect("libcelgl_shim.so built beside the test")
}

fn u16_at(b: &[u8], o: usize) -> usize {
    u16::from_le_bytes(b[o..o + 2].try_into().unwrap()) as usize
}
fn u32_at(b: &[u8], o: usize) -> usize {
    u32::from_le_bytes(b[o..o + 4].try_into().unwrap()) as usize
}
fn u64_at(b: &[u8], o: usize) -> usize {
    u64::from_le_bytes(b[o..o + 8].try_into().unwrap()) as usize
}

/// The defined global functions of a little-endian ELF64 shared object's dynamic symbol
/// table: what the dynamic linker lets a program bind.
fn exported_functions(elf: &[u8]) -> Vec<String> {
    assert_eq!(&elf[..4], b"\x7fELF");
    assert_eq!((elf[4], elf[5]), (2, 1), "ELF64, little-endian");
    let (shoff, shentsize, shnum) = (u64_at(elf, 0x28), u16_at(elf, 0x3A), u16_at(elf, 0x3C));
    let section = |i: usize| &elf[shoff + i * shentsize..shoff + (i + 1) * shentsize];
    let dynsym = (0..shnum).map(section).find(|s| u32_at(s, 4) == 11).expect("SHT_DYNSYM");
    let (off, size, link, entsize) =
        (u64_at(dynsym, 0x18), u64_at(dynsym, 0x20), u32_at(dynsym, 0x28), u64_at(dynsym, 0x38));
    let strtab = section(link);
    let strings = &elf[u64_at(strtab, 0x18)..u64_at(strtab, 0x18) + u64_at(strtab, 0x20)];
    let mut names = Vec::new();
    for sym in elf[off..off + size].chunks_exact(entsize) {
        let (info, shndx) = (sym[4], u16_at(sym, 6));
        let (bind, ty) = (info >> 4, info & 0xF);
        if shndx == 0 || ty != 2 || !(bind == 1 || bind == 2) {
            continue; // undefined, not a function, or local
        }
        let name = &strings[u32_at(sym, 0)..];
        let end = name.iter().position(|&c| c == 0).unwrap();
        names.push(String::from_utf8(name[..end].to_vec()).unwrap());
    }
    names
}

#[test]
fn every_exported_hook_is_handed_out_by_get_proc_address_and_dlsym() {
    let elf = std::fs::read(shim_library()).unwrap();
    let exported: Vec<String> = exported_functions(&elf)
        .into_iter()
        .filter(|n| n.starts_with("gl") || n.starts_with("egl") || n.starts_with("OSMesa"))
        .collect();
    assert!(exported.len() > 500, "only {} GL exports found: the ELF reader is wrong", exported.len());
    let mut missing = Vec::new();
    for name in &exported {
        let window_system = name.starts_with("glX") || name.starts_with("egl") || name.starts_with("OSMesa");
        // GetProcAddress hands out the GL hooks; dlsym on a GL library's handle all of them.
        if !window_system && celgl_shim::window::own_by_name(name.as_bytes(), false).is_none() {
            missing.push(format!("{name} (GetProcAddress)"));
        }
        if celgl_shim::window::own_by_name(name.as_bytes(), true).is_none() {
            missing.push(format!("{name} (dlsym)"));
        }
    }
    assert!(missing.is_empty(), "exported but not handed out: {missing:?}");
}

#[test]
fn the_tables_hold_only_exports() {
    let elf = std::fs::read(shim_library()).unwrap();
    let exported = exported_functions(&elf);
    for (name, _) in celgl_shim::generated::GL_EXPORTS.iter().chain(celgl_shim::generated::WINDOW_EXPORTS) {
        assert!(exported.iter().any(|e| e == name), "{name} is in a table but not exported");
    }
}
