//! `libcelgl_sameseed.so`: preloaded by `celgl snap` into both runs of a program (stock and
//! cel-shaded) so that a scene seeded from the clock and the process id is the same scene in
//! both.
//!
//! What it is for. The xscreensaver hacks seed their random generator in `ya_rand_init(0)`
//! (utils/yarandom.c), called twice at start (early in main, and again when the hack
//! initialises its window, ~70 ms later): `gettimeofday`, then
//! `seed = rot(rot(rot(999 * tv_sec, 11) + 1001 * tv_usec, 7) + 1003 * getpid(), 13)`. So
//! the microseconds and the pid both decide the scene (measured on Debian's 6.06
//! `gears` and `superquadrics`: those are their only wall-clock reads in the first seconds;
//! they animate per frame, not per second). glxgears has no randomness but turns by the wall
//! clock (gettimeofday per frame).
//!
//! The wall clock (`gettimeofday`, `time`, `clock_gettime` of CLOCK_REALTIME and
//! CLOCK_REALTIME_COARSE), for every caller in the process, so that all its parts agree:
//! it stands still at a fixed instant, [`EPOCH_S`] seconds after 1970 exactly, for the first
//! [`STILL_READS`] reads and at least [`STILL_NS`] after start, then runs on at the rate of
//! the real monotonic clock from there. Standing still (rather than a counter of reads or the
//! time since start) makes the value at the seed exact whatever else read the clock before it
//! and however long the start took; the two bounds, either of which keeps it still, make it
//! hold for a slow start and for a program that reads the clock often before seeding. The
//! cost: a program that waits on the wall clock (Xt timers) waits up to that long once, and
//! a program turning by the wall clock shows its first pose until then (glxgears' first
//! second: both frames of snap then show the same pose, which is the point). Other clocks
//! (CLOCK_MONOTONIC and the rest) are the real ones. Absolute deadlines the kernel
//! compares with the real clock (pthread_cond_timedwait on CLOCK_REALTIME, sem_timedwait)
//! would be years off: not used by the programs snap is for, and a reason why this is only
//! in `snap`, never in `celgl run`.
//!
//! The pid, only for calls from the main executable (the caller is found by unwinding one
//! frame past this library): libraries keep the real pid, which they use for real (libglvnd
//! calls getpid every frame to notice a fork; Mesa once). The program itself gets [`PID`],
//! above the kernel's largest possible pid (PID_MAX_LIMIT, 2^22), so a `kill(getpid(), ..)`
//! or a `/proc/<pid>` path of the program fails (ESRCH, ENOENT) instead of reaching another
//! process; the xscreensaver hacks use their pid only for the seed and for _NET_WM_PID.
//! When the caller cannot be found (no unwind information), the real pid is answered.

use libc::{c_int, c_void, clockid_t, pid_t, time_t, timespec, timeval};
use std::sync::atomic::{AtomicI64, AtomicU64, AtomicUsize, Ordering::Relaxed};
use std::sync::OnceLock;

/// The wall clock's fixed start: 2023-11-14 22:13:20 UTC (recent, so "a date before the
/// program was built" checks pass), with zero microseconds.
pub const EPOCH_S: i64 = 1_700_000_000;
/// The wall clock stands still for at least this many reads ...
pub const STILL_READS: u64 = 64;
/// ... and at least this long after the library is loaded (or first read).
pub const STILL_NS: i64 = 2_000_000_000;
/// The pid the main executable sees: above PID_MAX_LIMIT (4194304), so no process has it.
pub const PID: pid_t = 4_194_304 + 4096;
// PID_MAX_LIMIT on 64-bit Linux: every pid is below it.
const _: () = assert!(PID > 4_194_304);

const NS: i64 = 1_000_000_000;

/// The fake wall clock in ns since 1970, from the number of reads before this one, the time
/// since start, and the time since the clock started running (asked only once it runs).
pub fn wall_ns(reads_before: u64, since_start_ns: i64, running_ns: impl FnOnce() -> i64) -> i64 {
    if reads_before < STILL_READS || since_start_ns < STILL_NS {
        EPOCH_S * NS
    } else {
        EPOCH_S * NS + running_ns().max(0)
    }
}

type ClockGettime = unsafe extern "C" fn(clockid_t, *mut timespec) -> c_int;

/// The next clock_gettime (libc's), found once; the raw system call if there is none.
fn real_clock_gettime(clock: clockid_t, ts: *mut timespec) -> c_int {
    static REAL: AtomicUsize = AtomicUsize::new(0);
    let mut f = REAL.load(Relaxed);
    if f == 0 {
        f = unsafe { libc::dlsym(libc::RTLD_NEXT, c"clock_gettime".as_ptr()) } as usize;
        REAL.store(f, Relaxed);
    }
    if f != 0 && f != clock_gettime as *const () as usize {
        // SAFETY: dlsym found libc's clock_gettime, of this type.
        unsafe { std::mem::transmute::<usize, ClockGettime>(f)(clock, ts) }
    } else {
        unsafe { libc::syscall(libc::SYS_clock_gettime, clock as libc::c_long, ts) as c_int }
    }
}

// time_t and c_long are i64 here but not on every target.
#[allow(clippy::unnecessary_cast)]
fn monotonic_ns() -> i64 {
    let mut ts = timespec { tv_sec: 0, tv_nsec: 0 };
    real_clock_gettime(libc::CLOCK_MONOTONIC, &mut ts);
    ts.tv_sec as i64 * NS + ts.tv_nsec as i64
}

const UNSET: i64 = i64::MIN;
static START: AtomicI64 = AtomicI64::new(UNSET);
static RUNNING_SINCE: AtomicI64 = AtomicI64::new(UNSET);
static READS: AtomicU64 = AtomicU64::new(0);

/// Sets `cell` to `now` unless another thread set it first; returns the value it holds.
fn once(cell: &AtomicI64, now: i64) -> i64 {
    match cell.compare_exchange(UNSET, now, Relaxed, Relaxed) {
        Ok(_) => now,
        Err(v) => v,
    }
}

fn fake_wall_ns() -> i64 {
    let now = monotonic_ns();
    let start = once(&START, now);
    let reads = READS.fetch_add(1, Relaxed);
    wall_ns(reads, now - start, || now - once(&RUNNING_SINCE, now))
}

fn split(ns: i64) -> (i64, i64) {
    (ns.div_euclid(NS), ns.rem_euclid(NS))
}

/// # Safety
/// As libc's clock_gettime: `ts` is null or points to a timespec.
#[cfg_attr(not(test), no_mangle)]
pub unsafe extern "C" fn clock_gettime(clock: clockid_t, ts: *mut timespec) -> c_int {
    if (clock != libc::CLOCK_REALTIME && clock != libc::CLOCK_REALTIME_COARSE) || ts.is_null() {
        return real_clock_gettime(clock, ts);
    }
    let (s, ns) = split(fake_wall_ns());
    (*ts).tv_sec = s as time_t;
    (*ts).tv_nsec = ns as _;
    0
}

/// # Safety
/// As libc's gettimeofday: `tv` is null or points to a timeval, `tz` is null or points to
/// a struct timezone (filled with zeros, as glibc does).
#[cfg_attr(not(test), no_mangle)]
pub unsafe extern "C" fn gettimeofday(tv: *mut timeval, tz: *mut c_void) -> c_int {
    if !tz.is_null() {
        std::ptr::write_bytes(tz as *mut c_int, 0, 2);
    }
    if !tv.is_null() {
        let (s, ns) = split(fake_wall_ns());
        (*tv).tv_sec = s as time_t;
        (*tv).tv_usec = (ns / 1000) as _;
    }
    0
}

/// # Safety
/// As libc's time: `t` is null or points to a time_t.
#[cfg_attr(not(test), no_mangle)]
pub unsafe extern "C" fn time(t: *mut time_t) -> time_t {
    let s = split(fake_wall_ns()).0 as time_t;
    if !t.is_null() {
        *t = s;
    }
    s
}

/// Address ranges (PT_LOAD segments) of the main executable and of this library.
#[derive(Default)]
struct Spans {
    main: Vec<(usize, usize)>,
    ours: Vec<(usize, usize)>,
}

fn inside(spans: &[(usize, usize)], a: usize) -> bool {
    spans.iter().any(|&(lo, hi)| (lo..hi).contains(&a))
}

fn spans() -> &'static Spans {
    static SPANS: OnceLock<Spans> = OnceLock::new();
    SPANS.get_or_init(|| {
        unsafe extern "C" fn each(info: *mut libc::dl_phdr_info, _: usize, data: *mut c_void) -> c_int {
            let (info, out) = (&*info, &mut *(data as *mut (usize, Spans)));
            let phdrs = std::slice::from_raw_parts(info.dlpi_phdr, info.dlpi_phnum as usize);
            let segs: Vec<(usize, usize)> = phdrs
                .iter()
                .filter(|p| p.p_type == libc::PT_LOAD)
                .map(|p| {
                    let lo = info.dlpi_addr as usize + p.p_vaddr as usize;
                    (lo, lo + p.p_memsz as usize)
                })
                .collect();
            // The first object is always the main executable.
            if out.0 == 0 {
                out.1.main = segs.clone();
            }
            out.0 += 1;
            if inside(&segs, getpid as *const () as usize) {
                out.1.ours = segs;
            }
            0
        }
        let mut acc = (0usize, Spans::default());
        unsafe { libc::dl_iterate_phdr(Some(each), &mut acc as *mut _ as *mut c_void) };
        acc.1
    })
}

extern "C" {
    fn _Unwind_Backtrace(trace: extern "C" fn(*mut c_void, *mut c_void) -> c_int, arg: *mut c_void) -> c_int;
    fn _Unwind_GetIP(ctx: *mut c_void) -> usize;
}

/// The return address of the first frame outside this library: the caller of getpid.
fn caller() -> Option<usize> {
    extern "C" fn step(ctx: *mut c_void, arg: *mut c_void) -> c_int {
        let found = unsafe { &mut *(arg as *mut Option<usize>) };
        let ip = unsafe { _Unwind_GetIP(ctx) };
        if ip == 0 {
            return 5; // _URC_END_OF_STACK: stop
        }
        if inside(&spans().ours, ip) {
            return 0; // _URC_NO_REASON: go on
        }
        *found = Some(ip);
        5
    }
    let mut found = None;
    unsafe { _Unwind_Backtrace(step, &mut found as *mut _ as *mut c_void) };
    found
}

/// getpid: [`PID`] for the main executable, the real pid for everyone else.
#[cfg_attr(not(test), no_mangle)]
pub extern "C" fn getpid() -> pid_t {
    let real = unsafe { libc::syscall(libc::SYS_getpid) } as pid_t;
    match caller() {
        // The return address points after the call instruction, still inside the caller.
        Some(ip) if inside(&spans().main, ip - 1) => PID,
        _ => real,
    }
}

/// At load: the clock's start, and the address ranges (so that getpid in a signal handler
/// does not walk the loaded objects).
extern "C" fn init() {
    once(&START, monotonic_ns());
    spans();
}

#[used]
#[link_section = ".init_array"]
static INIT: extern "C" fn() = init;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_wall_clock_stands_still_until_both_bounds_then_runs() {
        let epoch = EPOCH_S * NS;
        assert_eq!(wall_ns(0, 0, || panic!("still")), epoch);
        assert_eq!(wall_ns(STILL_READS - 1, 10 * STILL_NS, || panic!("still")), epoch);
        assert_eq!(wall_ns(10 * STILL_READS, STILL_NS - 1, || panic!("still")), epoch);
        assert_eq!(wall_ns(STILL_READS, STILL_NS, || 0), epoch);
        assert_eq!(wall_ns(STILL_READS, STILL_NS, || 1_500), epoch + 1_500);
        assert_eq!(split(epoch + 1_500), (EPOCH_S, 1_500));
    }
}
