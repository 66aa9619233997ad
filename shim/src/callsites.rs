//! Call sites bound straight to the driver. A slotted export costs a forwarded call one jump
//! (its trampoline, `crate::slots`); the program's own call sites can skip even that. Where
//! an object of the program calls a slotted export through a lazily bound PLT entry (an
//! `R_X86_64_JUMP_SLOT` relocation whose GOT word lies outside the object's RELRO segment,
//! so the dynamic linker itself writes it on first call and the word is writable by design),
//! that word is kept equal to what the slot would jump to: the driver's function while the
//! slot points at it, celgl's export otherwise. [`mirror`] runs after every switch of the
//! slots, under the slots' lock, so a call site goes back to celgl before the thread that
//! switched makes its next call, as the slots do.
//!
//! What is touched, and why it cannot hurt the program:
//! - only JUMP_SLOT words (not GLOB_DAT: those give a function's address, whose identity the
//!   program may compare), only in writable, non-RELRO pages (BIND_NOW programs, whose GOT is
//!   read-only after start, keep the trampoline: nothing is mprotected), never celgl's own;
//! - only a word that holds celgl's export, the driver's function it was given by celgl, or
//!   (still lazily unbound) an address inside its own object, the PLT stub the dynamic linker
//!   would overwrite with the export, where the global lookup of the name does give celgl's
//!   export (not where a library preloaded before celgl wraps it); a word that first holds
//!   anything else (another interposer's, the program's own patch, a lookup that bypassed
//!   celgl) is never written; each store is a compare-and-swap from the value looked at;
//! - nothing at all under LD_AUDIT or LD_BIND_NOT (the loader's own reasons to bind words
//!   itself, or not at all);
//! - each store is one aligned 8-byte compare-and-swap (a racing call jumps through the old or
//!   the new target, both valid), made inside `dl_iterate_phdr`'s callback, which holds the
//!   loader's lock, so no object is unloaded under it; after an unload (the loader's
//!   `dlpi_subs` count tells) every object is scanned again, and a word keeps its claim where
//!   the same object still has the same word for the same export.
//!
//! Setting `bind-calls=off` leaves every call site as the dynamic linker bound it; it is read
//! once, at the first MakeCurrent (a reload of the settings does not change it).

/// Brings the program's bound call sites in line with the slots (see the module). Called by
/// `crate::slots` after each switch, with its lock held.
pub fn mirror() {
    #[cfg(all(target_arch = "x86_64", target_os = "linux"))]
    imp::mirror();
}

#[cfg(all(target_arch = "x86_64", target_os = "linux"))]
mod imp {
    use crate::generated::{REALS, SLOTS, SLOT_NAMES};
    use crate::real::Dlsym;
    use core::ffi::{c_int, c_void};
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::sync::Mutex;

    const PT_LOAD: u32 = 1;
    const PT_DYNAMIC: u32 = 2;
    const PT_GNU_RELRO: u32 = 0x6474_e552;
    const PF_X: u32 = 1;
    const PF_W: u32 = 2;
    const PF_R: u32 = 4;
    const DT_NULL: i64 = 0;
    const DT_PLTRELSZ: i64 = 2;
    const DT_STRTAB: i64 = 5;
    const DT_SYMTAB: i64 = 6;
    const DT_STRSZ: i64 = 10;
    const DT_PLTREL: i64 = 20;
    const DT_JMPREL: i64 = 23;
    const DT_RELA: u64 = 7;
    const R_X86_64_JUMP_SLOT: u64 = 7;
    /// Dynamic entries looked at before an object is given up as malformed.
    const MAX_DYNAMIC: usize = 4096;
    const PAGE: usize = 4096;

    #[repr(C)]
    struct Dyn {
        tag: i64,
        val: u64,
    }

    #[repr(C)]
    struct Rela {
        offset: u64,
        info: u64,
        addend: i64,
    }

    #[repr(C)]
    struct Sym {
        name: u32,
        info: u8,
        other: u8,
        shndx: u16,
        value: u64,
        size: u64,
    }

    /// Whether a call site's word is celgl's to write (decided on first sight, see the module).
    #[derive(Clone, Copy, PartialEq)]
    enum Claim {
        Unseen,
        Ours,
        Foreign,
    }

    struct Site {
        /// The GOT word's address.
        word: usize,
        slot: usize,
        /// celgl's export of the slot (what the loader binds the word to).
        export: usize,
        /// The object's code, where a lazily unbound word points (its PLT stub).
        code: (usize, usize),
        claim: Claim,
    }

    /// One loaded object's call sites of slotted exports, with what identifies it while no
    /// object has been unloaded (its load bias and program headers).
    struct Object {
        addr: usize,
        phdr: usize,
        sites: Vec<Site>,
    }

    struct Cache {
        /// The loader's counts of objects loaded and unloaded when the cache was made.
        adds: u64,
        subs: u64,
        objects: Vec<Object>,
        /// Slotted exports by name, sorted: (name, slot, the export's address).
        names: Vec<(&'static str, usize, usize)>,
        /// Per slot: the global lookup of its name gives celgl's export (the loader binds an
        /// unbound word of the base namespace to it). Looked up once, outside the walk (dlsym
        /// takes the loader's other lock).
        global: Vec<bool>,
        /// bind-calls, and neither LD_AUDIT nor LD_BIND_NOT set: read once.
        enabled: bool,
    }

    /// The call sites found so far. Process-wide because the slots and the program's GOT are;
    /// only used under `crate::slots`' lock (this Mutex only makes it shareable).
    static CACHE: Mutex<Option<Cache>> = Mutex::new(None);
    /// Sites and objects kept in line by the last mirror, for the log (written when they
    /// change). Process-wide as the sites are.
    static CENSUS: [AtomicUsize; 2] = [AtomicUsize::new(0), AtomicUsize::new(0)];

    /// The slotted exports by name, sorted: (name, slot, celgl's own definition). Looked up
    /// in celgl's own object (its handle's search starts there): a reference to the symbol
    /// from celgl's code would give another library's definition where one preloaded before
    /// celgl wraps it.
    fn slotted_names(dlsym: Dlsym) -> Vec<(&'static str, usize, usize)> {
        let mut info: libc::Dl_info = empty_info();
        // SAFETY: dladdr with an address inside celgl's object and a valid out-pointer.
        if unsafe { libc::dladdr(mirror as fn() as *const c_void, &mut info) } == 0 || info.dli_fname.is_null() {
            return Vec::new();
        }
        // SAFETY: dlopen of celgl's own, loaded file with RTLD_NOLOAD: a handle to it, or null.
        let own = unsafe { libc::dlopen(info.dli_fname, libc::RTLD_LAZY | libc::RTLD_NOLOAD) };
        if own.is_null() {
            return Vec::new();
        }
        let mut names: Vec<_> = SLOT_NAMES
            .iter()
            .enumerate()
            .filter_map(|(slot, (name, _))| {
                let c = std::ffi::CString::new(*name).ok()?;
                // SAFETY: the C library's dlsym with a live handle and a NUL-terminated name.
                let p = unsafe { dlsym(own, c.as_ptr()) } as usize;
                (p != 0).then_some((*name, slot, p))
            })
            .collect();
        names.sort_unstable_by(|a, b| a.0.cmp(b.0));
        names
    }

    /// A Dl_info for dladdr to fill.
    fn empty_info() -> libc::Dl_info {
        libc::Dl_info {
            dli_fname: core::ptr::null(),
            dli_fbase: core::ptr::null_mut(),
            dli_sname: core::ptr::null(),
            dli_saddr: core::ptr::null_mut(),
        }
    }

    fn new_cache() -> Cache {
        let env_set = |k: &str| std::env::var_os(k).is_some_and(|v| !v.is_empty());
        let dlsym = crate::real::real_dlsym();
        let enabled =
            crate::config::settings().bind_calls && !env_set("LD_AUDIT") && !env_set("LD_BIND_NOT") && dlsym.is_some();
        let names = match dlsym {
            Some(d) if enabled => slotted_names(d),
            _ => Vec::new(),
        };
        let mut global = vec![false; SLOTS.len()];
        if let Some(dlsym) = dlsym.filter(|_| enabled) {
            for &(name, slot, export) in &names {
                let Ok(c) = std::ffi::CString::new(name) else { continue };
                // SAFETY: the C library's dlsym with RTLD_DEFAULT and a NUL-terminated name.
                let found = unsafe { dlsym(libc::RTLD_DEFAULT, c.as_ptr()) } as usize;
                global[slot] = found == export;
            }
        }
        Cache { adds: 0, subs: 0, objects: Vec::new(), names, global, enabled }
    }

    struct Walk<'a> {
        cache: &'a mut Cache,
        /// Objects of the walk in progress, when the cache is rebuilt.
        fresh: Option<Vec<Object>>,
        rescan_all: bool,
        own: usize,
        first: bool,
        /// A step panicked (a bug): the walk stopped there.
        failed: bool,
    }

    pub fn mirror() {
        let mut guard = CACHE.lock().unwrap_or_else(|e| e.into_inner());
        let cache = guard.get_or_insert_with(new_cache);
        if !cache.enabled {
            return;
        }
        let mut walk =
            Walk { cache, fresh: None, rescan_all: false, own: mirror as fn() as usize, first: true, failed: false };
        // SAFETY: dl_iterate_phdr calls `visit` with a valid dl_phdr_info for each loaded
        // object, and the pointer to `walk` that lives across the call; `visit` does not
        // unwind (it catches panics).
        unsafe { libc::dl_iterate_phdr(Some(visit), &mut walk as *mut Walk as *mut c_void) };
        if let Some(mut fresh) = walk.fresh.take() {
            if walk.failed {
                // Keep what the walk did not reach, and walk everything again next time.
                fresh.append(&mut walk.cache.objects);
                walk.cache.adds = u64::MAX;
            }
            walk.cache.objects = fresh;
        }
        let sites = walk.cache.objects.iter().map(|o| o.sites.len()).sum();
        let objects = walk.cache.objects.iter().filter(|o| !o.sites.is_empty()).count();
        let before = (CENSUS[0].swap(sites, Ordering::Relaxed), CENSUS[1].swap(objects, Ordering::Relaxed));
        if before != (sites, objects) && crate::config::logging() {
            crate::config::log(&format!(
                "call sites: {sites} of the program's PLT words in {objects} objects follow the slots (bind-calls)"
            ));
        }
    }

    unsafe extern "C" fn visit(info: *mut libc::dl_phdr_info, size: usize, data: *mut c_void) -> c_int {
        let walk = data as *mut Walk;
        let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            // SAFETY: `data` is the Walk `mirror` passed, alive and not otherwise borrowed
            // while dl_iterate_phdr runs; `info` is valid for this callback.
            let (walk, info) = unsafe { (&mut *walk, &*info) };
            step(walk, info, size)
        }));
        caught.unwrap_or_else(|_| {
            // SAFETY: as above; the closure's borrow ended with the panic.
            unsafe { (*walk).failed = true };
            1 // a bug here stops the walk; `mirror` keeps every object for the next
        })
    }

    fn step(walk: &mut Walk, info: &libc::dl_phdr_info, size: usize) -> c_int {
        if walk.first {
            walk.first = false;
            // dlpi_adds/dlpi_subs follow dlpi_phnum: present where the size covers them.
            if size < core::mem::offset_of!(libc::dl_phdr_info, dlpi_subs) + 8 {
                return 1; // an old loader: no way to tell unloads, so nothing is touched
            }
            let (adds, subs) = (info.dlpi_adds, info.dlpi_subs);
            if adds == walk.cache.adds && subs == walk.cache.subs && !walk.cache.objects.is_empty() {
                let cache = &mut *walk.cache;
                for o in &mut cache.objects {
                    write_sites(&mut o.sites, &cache.global);
                }
                return 1; // nothing loaded or unloaded: the cached sites are all there is
            }
            walk.rescan_all = subs != walk.cache.subs;
            walk.cache.adds = adds;
            walk.cache.subs = subs;
            walk.fresh = Some(Vec::new());
        }
        let (addr, phdr) = (info.dlpi_addr as usize, info.dlpi_phdr as usize);
        let old = &mut walk.cache.objects;
        let kept = old.iter().position(|o| o.addr == addr && o.phdr == phdr).map(|i| old.swap_remove(i));
        let mut object = match kept {
            Some(o) if !walk.rescan_all => o,
            kept => {
                // After an unload an object at the same place may be another: its sites are
                // found again, each keeping its claim where the old had the same word for
                // the same export.
                let mut sites = scan(info, walk.own, &walk.cache.names).unwrap_or_default();
                if let Some(k) = kept {
                    for s in &mut sites {
                        if let Some(o) = k.sites.iter().find(|o| o.word == s.word && o.slot == s.slot) {
                            s.claim = o.claim;
                        }
                    }
                }
                Object { addr, phdr, sites }
            }
        };
        write_sites(&mut object.sites, &walk.cache.global);
        if let Some(fresh) = walk.fresh.as_mut() {
            fresh.push(object);
        }
        0
    }

    /// Each site's word set to its slot's target: the driver's function while the slot holds
    /// it, the export otherwise (see the module for which words are written). `global`: per
    /// slot, whether the loader would bind an unbound word to the export.
    fn write_sites(sites: &mut [Site], global: &[bool]) {
        for s in sites {
            if s.claim == Claim::Foreign {
                continue;
            }
            let slot = SLOTS[s.slot].load(Ordering::Relaxed) as usize;
            let real = REALS[s.slot].load(Ordering::Relaxed) as usize;
            let export = s.export;
            let target = if real != 0 && slot == real { real } else { export };
            // SAFETY: `word` is an aligned 8-byte word of a loaded object's writable GOT (its
            // JUMP_SLOT of this export, outside RELRO), still mapped: the loader's lock is held
            // and no object was unloaded since it was found. The loader writes it the same way.
            let cell = unsafe { AtomicUsize::from_ptr(s.word as *mut usize) };
            let now = cell.load(Ordering::Relaxed);
            let unbound = (s.code.0..s.code.1).contains(&now);
            let ours = match s.claim {
                Claim::Unseen => now == export || (unbound && global.get(s.slot) == Some(&true)),
                Claim::Ours => now == export || now == real,
                Claim::Foreign => false,
            };
            if !ours {
                // Not the loader's binding to celgl: another's, never written. (An unbound
                // word whose name celgl does not get from the global lookup stays unseen
                // until bound, then is the other library's.)
                if !(s.claim == Claim::Unseen && unbound) {
                    s.claim = Claim::Foreign;
                }
                continue;
            }
            s.claim = Claim::Ours;
            if now != target && cell.compare_exchange(now, target, Ordering::Relaxed, Ordering::Relaxed).is_err() {
                s.claim = Claim::Foreign; // written meanwhile by someone else: theirs
            }
        }
    }

    #[repr(C)]
    struct LinkMap {
        addr: usize,
        name: *const core::ffi::c_char,
        ld: *const Dyn,
        next: *const LinkMap,
        prev: *const LinkMap,
    }

    #[repr(C)]
    struct RDebug {
        version: c_int,
        map: *const LinkMap,
    }

    unsafe extern "C" {
        /// The dynamic linker's debugger interface: its list is the base namespace's objects.
        static _r_debug: RDebug;
    }

    /// Whether the object is one of the base link-map namespace, where the program and celgl
    /// live: an object of a `dlmopen` namespace binds its calls to its own libraries, and a
    /// still unbound word of it must not be given celgl's export.
    fn in_base_namespace(info: &libc::dl_phdr_info) -> bool {
        // SAFETY: the loader's list, read while dl_iterate_phdr holds the lock under which the
        // loader changes it; each entry is a live link_map whose first fields are these.
        unsafe {
            let mut m = core::ptr::addr_of!(_r_debug.map).read();
            let mut left = 1 << 16; // a list longer than this is not trusted
            while !m.is_null() && left > 0 {
                if (*m).addr == info.dlpi_addr as usize && (*m).name == info.dlpi_name {
                    return true;
                }
                m = (*m).next;
                left -= 1;
            }
        }
        false
    }

    /// The call sites of slotted exports among one object's lazily bound PLT words; None
    /// where its dynamic section cannot be read as expected (nothing is then touched in it).
    fn scan(info: &libc::dl_phdr_info, own: usize, names: &[(&'static str, usize, usize)]) -> Option<Vec<Site>> {
        let bias = info.dlpi_addr as usize;
        if info.dlpi_phdr.is_null() || info.dlpi_phnum == 0 || !in_base_namespace(info) {
            return None;
        }
        // SAFETY: the loader's program headers of this loaded object, dlpi_phnum of them.
        let phdrs = unsafe { std::slice::from_raw_parts(info.dlpi_phdr, info.dlpi_phnum as usize) };
        let span = |p: &libc::Elf64_Phdr| {
            let lo = bias.wrapping_add(p.p_vaddr as usize);
            (lo, lo.wrapping_add(p.p_memsz as usize))
        };
        let loads: Vec<_> = phdrs.iter().filter(|p| p.p_type == PT_LOAD).map(|p| (span(p), p.p_flags)).collect();
        if loads.iter().any(|&((lo, hi), _)| (lo..hi).contains(&own)) {
            return None; // celgl's own calls go through its own table, not its GOT
        }
        let relro: Vec<_> = phdrs
            .iter()
            .filter(|p| p.p_type == PT_GNU_RELRO)
            .map(|p| {
                let (lo, hi) = span(p);
                (lo & !(PAGE - 1), hi.div_ceil(PAGE) * PAGE)
            })
            .collect();
        let mapped = |a: usize, len: usize| {
            loads.iter().any(|&((lo, hi), _)| a >= lo && a.checked_add(len).is_some_and(|e| e <= hi))
        };
        let writable = |a: usize| {
            let Some(end) = a.checked_add(8) else { return false };
            a.is_multiple_of(8)
                && loads.iter().any(|&((lo, hi), f)| f & PF_W != 0 && f & PF_R != 0 && a >= lo && end <= hi)
                && !relro.iter().any(|&(lo, hi)| end > lo && a < hi)
        };
        // The loader relocates the dynamic section's addresses in place on x86-64, except where
        // the section is read-only (the vDSO, some linkers' output): either form is accepted.
        let addr_of = |v: u64| {
            let v = v as usize;
            if mapped(v, 1) {
                Some(v)
            } else {
                let a = bias.checked_add(v)?;
                mapped(a, 1).then_some(a)
            }
        };
        let dynamic = phdrs.iter().find(|p| p.p_type == PT_DYNAMIC)?;
        let dyn_at = bias.checked_add(dynamic.p_vaddr as usize)?;
        let count = (dynamic.p_memsz as usize / core::mem::size_of::<Dyn>()).min(MAX_DYNAMIC);
        if !mapped(dyn_at, count * core::mem::size_of::<Dyn>()) || !dyn_at.is_multiple_of(8) {
            return None;
        }
        // SAFETY: the object's PT_DYNAMIC, inside its mapped segments (checked), aligned.
        let dynamic = unsafe { std::slice::from_raw_parts(dyn_at as *const Dyn, count) };
        let (mut jmprel, mut pltrelsz, mut pltrel, mut symtab, mut strtab, mut strsz) = (None, 0, 0, None, None, 0);
        for d in dynamic.iter().take_while(|d| d.tag != DT_NULL) {
            match d.tag {
                DT_JMPREL => jmprel = Some(d.val),
                DT_PLTRELSZ => pltrelsz = d.val as usize,
                DT_PLTREL => pltrel = d.val,
                DT_SYMTAB => symtab = Some(d.val),
                DT_STRTAB => strtab = Some(d.val),
                DT_STRSZ => strsz = d.val as usize,
                _ => {}
            }
        }
        let Some(jmprel) = jmprel else { return Some(Vec::new()) }; // no PLT: nothing to bind
        if pltrel != DT_RELA {
            return None;
        }
        let (jmprel, symtab, strtab) = (addr_of(jmprel)?, addr_of(symtab?)?, addr_of(strtab?)?);
        let n = pltrelsz / core::mem::size_of::<Rela>();
        if !mapped(jmprel, n * core::mem::size_of::<Rela>())
            || !mapped(strtab, strsz)
            || !jmprel.is_multiple_of(8)
            || !symtab.is_multiple_of(8)
        {
            return None;
        }
        // SAFETY: the object's PLT relocations and string table, inside its mapped segments
        // (checked), aligned.
        let (relas, strings) = unsafe {
            (
                std::slice::from_raw_parts(jmprel as *const Rela, n),
                std::slice::from_raw_parts(strtab as *const u8, strsz),
            )
        };
        let code = loads
            .iter()
            .filter(|(_, f)| f & PF_X != 0)
            .fold((usize::MAX, 0), |(lo, hi), &((a, b), _)| (lo.min(a), hi.max(b)));
        let mut sites = Vec::new();
        for r in relas {
            if r.info & 0xffff_ffff != R_X86_64_JUMP_SLOT {
                continue;
            }
            let sym_at = symtab.checked_add((r.info >> 32) as usize * core::mem::size_of::<Sym>())?;
            if !mapped(sym_at, core::mem::size_of::<Sym>()) {
                continue;
            }
            // SAFETY: a symbol table entry the relocation names, inside the mapped segments.
            let sym = unsafe { &*(sym_at as *const Sym) };
            let Some(name) = strings.get(sym.name as usize..).and_then(|s| s.split(|&b| b == 0).next()) else {
                continue;
            };
            let Ok(name) = std::str::from_utf8(name) else { continue };
            let Ok(i) = names.binary_search_by(|(n, _, _)| (*n).cmp(name)) else { continue };
            let word = bias.wrapping_add(r.offset as usize);
            if !writable(word) {
                continue; // BIND_NOW or otherwise read-only: left as the loader bound it
            }
            let (_, slot, export) = names[i];
            sites.push(Site { word, slot, export, code, claim: Claim::Unseen });
        }
        Some(sites)
    }
}
