//! Fuzzes the shim itself: a random stream of GL 1.x calls, decoded from the input, goes
//! through celgl_shim's exported hooks (the same functions libcelgl_shim.so exports) to the
//! real driver, Mesa's OSMesa (llvmpipe). See ../README.md.
//!
//! How it reaches the shim and the driver: the fuzz crate links the shim's rlib, so the
//! shim's code is instrumented (coverage, AddressSanitizer) and the harness calls its exports
//! as Rust functions (`celgl_shim::hooks::glBegin`, `celgl_shim::generated::glVertex3f`, ...).
//! libOSMesa is dlopened RTLD_GLOBAL before the first shim call; the shim's real-function
//! lookup, dlsym(RTLD_NEXT) from the harness executable, then finds the driver's functions in
//! it (never the executable's own hooks: RTLD_NEXT starts after the caller's object), exactly
//! as it finds them behind a preload. The contexts are created and made current through the
//! shim's OSMesaCreateContextExt/OSMesaMakeCurrent, so celgl follows them.
//!
//! The celgl mode is per process (the shim reads CELGL_CONFIG once): run the target once per
//! mode, `CELGL_CONFIG=mode=split cargo +nightly fuzz run shim_stream`. Unset means auto.
//!
//! The stream never makes calls that the driver itself would crash on: every pointer it passes
//! is a harness buffer large enough for what GL reads (all client arrays of all units point
//! into harness buffers from the start, indices and ranges stay below `N`), so a crash is
//! celgl's. A panic anywhere aborts (libfuzzer-sys's panic hook), also one the shim would
//! catch in a real host: such a panic switches celgl off for that context.
//!
//! Each input ends clean (open primitive and list ended, stacks popped, the state put back to
//! GL's defaults, errors drained), so inputs are independent. `CELGL_FUZZ_TRACE=1` prints every
//! call the harness makes, to stderr: run the target on one input to get a reproducer.
#![no_main]

use celgl::gl as e;
use celgl_shim::generated::*;
use celgl_shim::hooks::*;
use celgl_shim::window::{OSMesaCreateContextExt, OSMesaMakeCurrent};
use libfuzzer_sys::fuzz_target;
use std::ffi::c_void;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::OnceLock;

/// Vertices in the client arrays; every index and range stays below it.
const N: usize = 64;
/// Bytes in each client array buffer: the largest read is an offset of 64 bytes, 63 strides
/// of 64 bytes and four doubles.
const ARRAY_BYTES: usize = 8192;
const W: i32 = 32;
const H: i32 = 32;
/// Calls per input at most (bounds the time of one input).
const MAX_OPS: usize = 3000;

static TRACE: AtomicBool = AtomicBool::new(false);

/// Arguments as the trace shows them.
trait Show {
    fn show(&self) -> String;
}
impl Show for u32 {
    fn show(&self) -> String {
        if *self >= 0x100 {
            format!("{self:#x}")
        } else {
            self.to_string()
        }
    }
}
macro_rules! show_debug {
    ($($t:ty),*) => { $(impl Show for $t { fn show(&self) -> String { format!("{self:?}") } })* };
}
show_debug!(u8, i8, u16, i16, i32, f32, f64);
impl<T> Show for *const T {
    fn show(&self) -> String {
        "&buf".into()
    }
}
impl<T> Show for *mut T {
    fn show(&self) -> String {
        if self.is_null() {
            "NULL".into()
        } else {
            "&buf".into()
        }
    }
}

fn trace_call(name: &str, args: &[String]) {
    eprintln!("{name}({})", args.join(", "));
}
fn note(what: impl FnOnce() -> String) {
    if TRACE.load(Ordering::Relaxed) {
        eprintln!("  // {}", what());
    }
}

/// One call of a shim export, traced when asked; with CELGL_FUZZ_STOCK=1 the driver's own
/// function of that name instead (the same stream without celgl, to tell whose crash a crash
/// is). Arguments are plain values (evaluated twice when tracing).
macro_rules! gl {
    ($f:ident($($a:expr),* $(,)?)) => {{
        if TRACE.load(Ordering::Relaxed) {
            trace_call(stringify!($f), &[$(Show::show(&$a)),*]);
        }
        static NAME: &str = stringify!($f);
        LAST_CALL.store(&NAME as *const &str as *mut &str, Ordering::Relaxed);
        #[allow(unused_mut)]
        let mut fp: unsafe extern "C" fn($(gl!(@ty $a)),*) -> _ = $f;
        if STOCK.load(Ordering::Relaxed) {
            static P: AtomicUsize = AtomicUsize::new(0);
            // SAFETY: the driver's function of the same name, whose signature is the export's.
            fp = unsafe { std::mem::transmute::<usize, _>(stock_fn(&P, concat!(stringify!($f), "\0"))) };
        }
        #[allow(unused_unsafe)]
        // SAFETY: a GL call with arguments the driver accepts or rejects with an error: every
        // pointer is a harness buffer at least as large as the call reads.
        let r = unsafe { fp($($a),*) };
        r
    }};
    (@ty $a:expr) => { _ };
}

static STOCK: AtomicBool = AtomicBool::new(false);
/// CELGL_FUZZ_RECURSIVE_LISTS=1: lists may call any list (to replay artifacts found so).
static RECURSIVE_LISTS: AtomicBool = AtomicBool::new(false);
/// The name of the call made last (for the watchdog).
static LAST_CALL: std::sync::atomic::AtomicPtr<&str> = std::sync::atomic::AtomicPtr::new(std::ptr::null_mut());

/// When the input running now started (ms since the epoch; 0 between inputs).
static STARTED_MS: AtomicUsize = AtomicUsize::new(0);

fn now_ms() -> usize {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_millis() as usize).unwrap_or(0)
}

/// CELGL_FUZZ_WATCHDOG=SECONDS: when one input runs longer, gdb prints every thread's stack
/// (once), to see where a slow input spends its time.
fn start_watchdog() {
    let Some(secs) = std::env::var("CELGL_FUZZ_WATCHDOG").ok().and_then(|v| v.parse::<usize>().ok()) else {
        return;
    };
    std::thread::spawn(move || loop {
        std::thread::sleep(std::time::Duration::from_millis(500));
        let t = STARTED_MS.load(Ordering::Relaxed);
        if t != 0 && now_ms().saturating_sub(t) > secs * 1000 {
            let last = LAST_CALL.load(Ordering::Relaxed);
            // SAFETY: null or the address of one of the macro's static names.
            let last = if last.is_null() { "none" } else { unsafe { *last } };
            eprintln!("shim_stream: watchdog: one input has run for over {secs} s, in {last}; stacks:");
            let pid = std::process::id().to_string();
            let _ = std::process::Command::new("gdb")
                .args(["-batch", "-p", &pid, "-ex", "thread apply all bt 40"])
                .status();
            return;
        }
    });
}

/// The dlopen handle of libOSMesa.
static OSMESA: AtomicUsize = AtomicUsize::new(0);

/// The driver's own function `name` (NUL-terminated), cached in `cache`.
fn stock_fn(cache: &AtomicUsize, name: &str) -> usize {
    let mut p = cache.load(Ordering::Relaxed);
    if p == 0 {
        // The C library's dlsym: this executable's own dlsym is the shim's hook.
        let dlsym = celgl_shim::real::real_dlsym().expect("dlsym");
        let h = OSMESA.load(Ordering::Relaxed) as *mut c_void;
        // SAFETY: dlsym on the handle dlopen gave, with a NUL-terminated name.
        p = unsafe { dlsym(h, name.as_ptr() as *const std::ffi::c_char) } as usize;
        assert!(p != 0, "libOSMesa has no {name}");
        cache.store(p, Ordering::Relaxed);
    }
    p
}

/// A buffer whose end touches an inaccessible page: values put there can be read exactly as
/// far as GL reads them, and a read beyond (by celgl) faults.
struct Fence(usize);

impl Fence {
    fn new() -> Fence {
        // SAFETY: an anonymous private mapping of two pages, the second made inaccessible.
        unsafe {
            let p = libc::mmap(
                std::ptr::null_mut(),
                8192,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
                -1,
                0,
            );
            assert!(p != libc::MAP_FAILED);
            assert_eq!(libc::mprotect((p as *mut u8).add(4096) as *mut c_void, 4096, libc::PROT_NONE), 0);
            Fence(p as usize)
        }
    }
    /// `v` placed so that its last element ends at the inaccessible page.
    fn put<T: Copy>(&self, v: &[T]) -> *const T {
        let bytes = std::mem::size_of_val(v);
        assert!(bytes <= 4096);
        // SAFETY: within the accessible first page; aligned for T since 4096 and the size
        // are multiples of T's alignment (T is at most 8 bytes here).
        unsafe {
            let dst = (self.0 as *mut u8).add(4096 - bytes) as *mut T;
            std::ptr::copy_nonoverlapping(v.as_ptr(), dst, v.len());
            dst
        }
    }
}

struct Bytes<'a> {
    d: &'a [u8],
    i: usize,
}

impl Bytes<'_> {
    fn done(&self) -> bool {
        self.i >= self.d.len()
    }
    fn u8(&mut self) -> u8 {
        let b = self.d.get(self.i).copied().unwrap_or(0);
        self.i += 1;
        b
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes([self.u8(), self.u8(), self.u8(), self.u8()])
    }
    fn i32(&mut self) -> i32 {
        match self.u8() % 4 {
            0 => self.u32() as i32,
            1 => [0, 1, -1, i32::MAX, i32::MIN, 255, 32767, -32768][self.u8() as usize % 8],
            _ => (self.u8() as i8) as i32,
        }
    }
    /// Raw bit patterns, a table of special values (NaN, infinities, huge, subnormal), or
    /// small ordinary values.
    fn f32(&mut self) -> f32 {
        const SPECIAL: [f32; 24] = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            -0.5,
            2.0,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            1e-38,
            -1e-38,
            1e38,
            -1e38,
            f32::MAX,
            f32::MIN,
            f32::MIN_POSITIVE,
            1e-45, // smallest subnormal
            -1e-45,
            f32::EPSILON,
            90.0,
            180.0,
            128.0,
            1e-6,
        ];
        match self.u8() % 5 {
            0 => f32::from_bits(self.u32()),
            1 => SPECIAL[self.u8() as usize % SPECIAL.len()],
            _ => (self.u8() as i8) as f32 / 16.0,
        }
    }
    fn f64(&mut self) -> f64 {
        match self.u8() % 6 {
            0 => f64::from_bits(u64::from(self.u32()) | (u64::from(self.u32()) << 32)),
            1 => [f64::MAX, f64::MIN, 1e300, -1e-300, 5e-324, f64::NAN][self.u8() as usize % 6],
            _ => self.f32() as f64,
        }
    }
    /// Mostly an enum from `table`, sometimes any u32.
    fn pick(&mut self, table: &[u32]) -> u32 {
        let b = self.u8();
        if b < 232 {
            table[b as usize % table.len()]
        } else {
            self.u32()
        }
    }
    fn below(&mut self, n: usize) -> usize {
        self.u8() as usize % n
    }
}

const PRIMS: &[u32] = &[
    e::POINTS,
    e::LINES,
    e::LINE_LOOP,
    e::LINE_STRIP,
    e::TRIANGLES,
    e::TRIANGLE_STRIP,
    e::TRIANGLE_FAN,
    e::QUADS,
    e::QUAD_STRIP,
    e::POLYGON,
    e::TRIANGLES,
    e::QUADS,
    10, // one past GL_POLYGON
    0xffff,
];
const CAPS: &[u32] = &[
    e::LIGHTING,
    e::LIGHTING,
    e::LIGHT0,
    e::LIGHT0,
    e::LIGHT0 + 1,
    e::LIGHT0 + 2,
    e::LIGHT0 + 7,
    e::LIGHT0 + 8, // one past the last light
    e::NORMALIZE,
    e::RESCALE_NORMAL,
    e::COLOR_MATERIAL,
    e::TEXTURE_1D,
    e::TEXTURE_2D,
    e::TEXTURE_3D,
    e::TEXTURE_CUBE_MAP,
    e::FOG,
    e::TEXTURE_GEN_S,
    e::TEXTURE_GEN_T,
    e::TEXTURE_GEN_R,
    e::TEXTURE_GEN_Q,
    e::CULL_FACE,
    e::DEPTH_TEST,
    e::BLEND,
    e::COLOR_SUM,
    e::ALPHA_TEST,
    e::POLYGON_OFFSET_FILL,
    e::VERTEX_PROGRAM_TWO_SIDE,
    e::LINE_SMOOTH,
    0,
];
const LIGHTS: &[u32] =
    &[e::LIGHT0, e::LIGHT0, e::LIGHT0 + 1, e::LIGHT0 + 3, e::LIGHT0 + 7, e::LIGHT0 + 8, e::LIGHT0 - 1, 0];
const LIGHT_PNAMES: &[u32] = &[
    e::AMBIENT,
    e::DIFFUSE,
    e::SPECULAR,
    e::POSITION,
    e::POSITION,
    e::SPOT_DIRECTION,
    e::SPOT_EXPONENT,
    e::SPOT_CUTOFF,
    e::CONSTANT_ATTENUATION,
    e::LINEAR_ATTENUATION,
    e::QUADRATIC_ATTENUATION,
    e::EMISSION,
];
const FACES: &[u32] = &[e::FRONT, e::BACK, e::FRONT_AND_BACK, e::FRONT_AND_BACK, 0];
const MATERIAL_PNAMES: &[u32] = &[
    e::AMBIENT,
    e::DIFFUSE,
    e::SPECULAR,
    e::EMISSION,
    e::SHININESS,
    e::AMBIENT_AND_DIFFUSE,
    e::COLOR_INDEXES,
    e::POSITION,
];
const MODEL_PNAMES: &[u32] =
    &[e::LIGHT_MODEL_AMBIENT, e::LIGHT_MODEL_TWO_SIDE, e::LIGHT_MODEL_LOCAL_VIEWER, e::LIGHT_MODEL_COLOR_CONTROL];
const COLOR_CONTROLS: &[u32] = &[e::SINGLE_COLOR, e::SEPARATE_SPECULAR_COLOR, 0];
const CM_MODES: &[u32] = &[e::AMBIENT_AND_DIFFUSE, e::DIFFUSE, e::AMBIENT, e::SPECULAR, e::EMISSION, e::SHININESS];
const MATRIX_MODES: &[u32] = &[e::MODELVIEW, e::MODELVIEW, e::PROJECTION, e::TEXTURE, e::COLOR, 0x1703];
const MASKS: &[u32] = &[
    e::LIGHTING_BIT,
    e::ENABLE_BIT,
    e::TRANSFORM_BIT,
    e::TEXTURE_BIT,
    e::CURRENT_BIT,
    e::POLYGON_BIT,
    e::FOG_BIT,
    e::ALL_ATTRIB_BITS,
    e::ENABLE_BIT | e::LIGHTING_BIT,
    0,
];
const CLIENT_MASKS: &[u32] = &[e::CLIENT_VERTEX_ARRAY_BIT, e::CLIENT_PIXEL_STORE_BIT, e::CLIENT_ALL_ATTRIB_BITS, 0];
const LIST_MODES: &[u32] = &[e::COMPILE, e::COMPILE, e::COMPILE_AND_EXECUTE, 0];
/// List names: a few small ones (so lists meet each other), 0 (invalid), huge.
const LIST_NAMES: &[u32] = &[1, 2, 3, 4, 5, 1, 2, 0, 0xffff_fff0];
const CALL_LISTS_TYPES: &[u32] = &[
    e::UNSIGNED_BYTE,
    e::BYTE,
    e::SHORT,
    e::UNSIGNED_SHORT,
    e::INT,
    e::UNSIGNED_INT,
    e::FLOAT,
    e::GL_2_BYTES,
    e::GL_3_BYTES,
    e::GL_4_BYTES,
    0,
];
const SHADE_MODELS: &[u32] = &[e::SMOOTH, e::FLAT, 0];
const POLYGON_MODES: &[u32] = &[e::FILL, e::LINE, e::POINT, 0];
const TEX_TARGETS: &[u32] = &[e::TEXTURE_2D, e::TEXTURE_2D, e::TEXTURE_1D, e::TEXTURE_3D, e::TEXTURE_CUBE_MAP, 0];
const TEX_ENV_MODES: &[u32] = &[e::MODULATE, e::REPLACE, e::DECAL, e::BLEND, e::ADD, e::COMBINE, 0];
const COORDS: &[u32] = &[e::S, e::T, e::R, e::Q, 0];
const TEXGEN_MODES: &[u32] = &[e::OBJECT_LINEAR, e::EYE_LINEAR, e::SPHERE_MAP, e::NORMAL_MAP, e::REFLECTION_MAP, 0];
const FOG_MODES: &[u32] = &[e::LINEAR, e::EXP, e::EXP2, 0];
const FOG_SOURCES: &[u32] = &[e::FRAGMENT_DEPTH, e::FOG_COORD, 0];
const ARRAY_CAPS: &[u32] = &[
    e::VERTEX_ARRAY,
    e::VERTEX_ARRAY,
    e::NORMAL_ARRAY,
    e::NORMAL_ARRAY,
    e::COLOR_ARRAY,
    e::TEXTURE_COORD_ARRAY,
    e::SECONDARY_COLOR_ARRAY,
    e::FOG_COORD_ARRAY,
    e::EDGE_FLAG_ARRAY,
    e::INDEX_ARRAY,
    0,
];
const INTERLEAVED: &[u32] = &[
    e::V2F,
    e::V3F,
    e::C4UB_V2F,
    e::C4UB_V3F,
    e::C3F_V3F,
    e::N3F_V3F,
    e::C4F_N3F_V3F,
    e::T2F_V3F,
    e::T4F_V4F,
    e::T2F_C4UB_V3F,
    e::T2F_C3F_V3F,
    e::T2F_N3F_V3F,
    e::T2F_C4F_N3F_V3F,
    e::T4F_C4F_N3F_V4F,
    0,
];
const GET_PNAMES: &[u32] = &[
    e::CURRENT_COLOR,
    e::CURRENT_NORMAL,
    e::CURRENT_TEXTURE_COORDS,
    e::MODELVIEW_MATRIX,
    e::PROJECTION_MATRIX,
    e::TEXTURE_MATRIX,
    e::LIGHT_MODEL_AMBIENT,
    e::MATRIX_MODE,
    e::ACTIVE_TEXTURE,
    e::LIGHTING,
    e::SHADE_MODEL,
    e::POLYGON_MODE,
    e::MODELVIEW_STACK_DEPTH,
    e::ATTRIB_STACK_DEPTH,
    e::LIST_INDEX,
    e::TEXTURE_BINDING_2D,
    e::CURRENT_PROGRAM,
    e::CURRENT_RASTER_POSITION,
    e::FOG_COLOR,
];
const GET_LIGHT_PNAMES: &[u32] =
    &[e::AMBIENT, e::DIFFUSE, e::SPECULAR, e::POSITION, e::SPOT_DIRECTION, e::SPOT_CUTOFF, e::QUADRATIC_ATTENUATION];
const GET_MATERIAL_PNAMES: &[u32] = &[e::AMBIENT, e::DIFFUSE, e::SPECULAR, e::EMISSION, e::SHININESS, e::COLOR_INDEXES];
/// Every cap the stream may switch on, switched off at the end of an input.
const RESET_CAPS: &[u32] = &[
    e::LIGHTING,
    e::NORMALIZE,
    e::RESCALE_NORMAL,
    e::COLOR_MATERIAL,
    e::FOG,
    e::CULL_FACE,
    e::DEPTH_TEST,
    e::BLEND,
    e::COLOR_SUM,
    e::ALPHA_TEST,
    e::POLYGON_OFFSET_FILL,
    e::VERTEX_PROGRAM_TWO_SIDE,
    e::LINE_SMOOTH,
];
const UNIT_CAPS: &[u32] = &[
    e::TEXTURE_1D,
    e::TEXTURE_2D,
    e::TEXTURE_3D,
    e::TEXTURE_CUBE_MAP,
    e::TEXTURE_GEN_S,
    e::TEXTURE_GEN_T,
    e::TEXTURE_GEN_R,
    e::TEXTURE_GEN_Q,
];
/// Texture units with coordinates and matrices in Mesa's fixed function.
const UNITS: u32 = 8;

/// The process's GL side: two contexts sharing lists, their colour buffers, the client
/// arrays. Created once; the driver keeps pointers into the buffers.
struct World {
    ctx: [usize; 2],
    buf: [usize; 2],
    /// Client array storage: vertex, normal, colour, texcoord, secondary colour, fog
    /// coordinate, edge flag, colour index, interleaved.
    arrays: Vec<usize>,
    pristine: Vec<u8>,
    fence: [Fence; 2],
}

fn array_ptr(w: &World, k: usize) -> *mut u8 {
    w.arrays[k] as *mut u8
}

/// Ordinary contents for the client arrays (a deterministic sphere-ish mesh).
fn pristine() -> Vec<u8> {
    let mut v = Vec::with_capacity(ARRAY_BYTES);
    let mut x: u32 = 0x1234_5678;
    while v.len() < ARRAY_BYTES {
        x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        let f = ((x >> 8) as f32 / (1 << 24) as f32) * 2.0 - 1.0;
        v.extend_from_slice(&f.to_le_bytes());
    }
    v
}

fn make_current(w: &World, i: usize) -> bool {
    let (ctx, buf) = (w.ctx[i] as *mut c_void, w.buf[i] as *mut c_void);
    gl!(OSMesaMakeCurrent(ctx, buf, e::UNSIGNED_BYTE, W, H)) != 0
}

fn last_input_path() -> Option<&'static std::path::Path> {
    static PATH: OnceLock<Option<std::path::PathBuf>> = OnceLock::new();
    PATH.get_or_init(|| std::env::var_os("CELGL_FUZZ_LAST").map(Into::into)).as_deref()
}

fn world() -> &'static World {
    static WORLD: OnceLock<World> = OnceLock::new();
    WORLD.get_or_init(|| {
        let flag = |k| std::env::var_os(k).is_some_and(|v| v != "0");
        TRACE.store(flag("CELGL_FUZZ_TRACE"), Ordering::Relaxed);
        STOCK.store(flag("CELGL_FUZZ_STOCK"), Ordering::Relaxed);
        RECURSIVE_LISTS.store(flag("CELGL_FUZZ_RECURSIVE_LISTS"), Ordering::Relaxed);
        start_watchdog();
        // Before the first shim call: llvmpipe on this thread, no disk shader cache.
        for (k, v) in [("LP_NUM_THREADS", "0"), ("MESA_SHADER_CACHE_DISABLE", "true")] {
            if std::env::var_os(k).is_none() {
                std::env::set_var(k, v);
            }
        }
        let mut lib = std::ptr::null_mut();
        for name in [c"libOSMesa.so.8", c"libOSMesa.so.6", c"libOSMesa.so"] {
            // SAFETY: dlopen with a valid name; RTLD_GLOBAL so that the shim's RTLD_NEXT
            // lookups from this executable find the driver.
            lib = unsafe { libc::dlopen(name.as_ptr(), libc::RTLD_NOW | libc::RTLD_GLOBAL) };
            if !lib.is_null() {
                break;
            }
        }
        assert!(!lib.is_null(), "shim_stream needs libOSMesa (scripts/setup-deps installs libosmesa6-dev)");
        OSMESA.store(lib as usize, Ordering::Relaxed);
        if STOCK.load(Ordering::Relaxed) {
            eprintln!("shim_stream: CELGL_FUZZ_STOCK: calling the driver directly, without celgl");
        } else {
            eprintln!(
                "shim_stream: CELGL_CONFIG={:?}",
                std::env::var("CELGL_CONFIG").unwrap_or_else(|_| "(unset: mode=auto)".into())
            );
        }
        const OSMESA_RGBA: u32 = e::RGBA;
        let c0 = gl!(OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, std::ptr::null_mut::<c_void>()));
        assert!(!c0.is_null(), "OSMesaCreateContextExt failed");
        let c1 = gl!(OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, c0));
        assert!(!c1.is_null(), "OSMesaCreateContextExt (shared) failed");
        let color = || Box::leak(vec![0u8; (W * H * 4) as usize].into_boxed_slice()).as_mut_ptr() as usize;
        let pristine = pristine();
        let arrays = (0..9).map(|_| Box::leak(pristine.clone().into_boxed_slice()).as_mut_ptr() as usize).collect();
        let w = World {
            ctx: [c0 as usize, c1 as usize],
            buf: [color(), color()],
            arrays,
            pristine,
            fence: [Fence::new(), Fence::new()],
        };
        for i in [1, 0] {
            assert!(make_current(&w, i), "OSMesaMakeCurrent failed");
            default_pointers(&w);
        }
        // Real GL resolved through the shim's table, not back into the harness's own hooks.
        let real = celgl_shim::real::gl().glBegin.map(|f| f as usize);
        assert!(
            STOCK.load(Ordering::Relaxed) || real.is_some_and(|p| p != glBegin as *const () as usize),
            "the shim's real glBegin is its own export"
        );
        w
    })
}

/// Every client array of every unit points into a harness buffer, so enabling any of them at
/// any time is safe for the driver.
fn default_pointers(w: &World) {
    let p = |k| array_ptr(w, k) as *const c_void;
    for u in 0..UNITS {
        let unit = e::TEXTURE0 + u;
        gl!(glClientActiveTexture(unit));
        gl!(glTexCoordPointer(4, e::FLOAT, 0, p(3)));
    }
    gl!(glClientActiveTexture(e::TEXTURE0));
    gl!(glVertexPointer(4, e::FLOAT, 0, p(0)));
    gl!(glNormalPointer(e::FLOAT, 0, p(1)));
    gl!(glColorPointer(4, e::FLOAT, 0, p(2)));
    gl!(glSecondaryColorPointer(3, e::FLOAT, 0, p(4)));
    gl!(glFogCoordPointer(e::FLOAT, 0, p(5)));
    gl!(glEdgeFlagPointer(0, p(6)));
    gl!(glIndexPointer(e::FLOAT, 0, p(7)));
}

/// What one input touched, to put back at its end.
#[derive(Default)]
struct Touched {
    textures: Vec<u32>,
    lists: Vec<u32>,
    second_context: bool,
    /// The context current now (None after a release), and per context whether a list may be
    /// compiling and a glBegin may be open (set by any such call, so erring on "yes").
    cur: Option<usize>,
    /// Index 2: no context current, where celgl still follows the calls (in a context of
    /// its own) though the driver ignores them.
    compiling: [bool; 3],
    begun: [bool; 3],
    /// Whether the list compiling may hold a glCallList(s).
    list_called: [bool; 3],
    /// The name of the list compiling and how many glCallList it holds.
    compiling_name: [u32; 3],
    calls_in_list: [usize; 3],
    /// A second glNewList came while one compiled (GL keeps the first; which one the
    /// glEndList ends is not followed here).
    compile_ambiguous: [bool; 3],
    /// The names the list compiling calls.
    called_in_compile: [Vec<u32>; 3],
    /// Lists of this input that surely exist and call no list (the share group's: both
    /// contexts share lists). Stock Mesa 22.3 crashes at the glEndList of a list that replays
    /// through its loopback (an attribute first given after a vertex) if any list it calls,
    /// however deep, does not exist (`replace_op_vertex_list_recursively` follows a null
    /// pointer): while compiling, only these are called.
    leaf_lists: Vec<u32>,
    released: bool,
}

impl Touched {
    fn slot(&self) -> usize {
        self.cur.unwrap_or(2)
    }
    fn set(&mut self, f: impl FnOnce(&mut Touched, usize)) {
        f(self, self.slot())
    }
    /// Stock Mesa (22.3) itself crashes at glEndList after glCallList(s) between a compiled
    /// glBegin and glEnd: such calls are left out.
    fn list_call_crashes_mesa(&self) -> bool {
        let c = self.slot();
        self.compiling[c] && self.begun[c]
    }
    /// Stock Mesa also crashes at glEndList with a compiled glBegin still open when the list
    /// holds a glCallList(s): the harness ends the primitive first.
    fn end_list_crashes_mesa(&self) -> bool {
        let c = self.slot();
        self.compiling[c] && self.begun[c] && self.list_called[c]
    }
    fn list_called(&mut self) {
        self.set(|t, c| {
            t.list_called[c] |= t.compiling[c];
            t.calls_in_list[c] += 1;
        });
    }
    /// Lists only call lists of lower names, at most 4 times each: the list graph stays
    /// acyclic and small. A list that calls itself twice makes glCallList exponential in
    /// stock Mesa too (2^64 executions at its nesting limit of 64).
    fn list_call_allowed(&self, name: u32) -> bool {
        RECURSIVE_LISTS.load(Ordering::Relaxed) || {
            let c = self.slot();
            !self.compiling[c] || (name < self.compiling_name[c] && self.calls_in_list[c] < 4)
        }
    }
    /// While a list compiles in a context, it calls only lists that surely exist and call
    /// none ([`Touched::leaf_lists`]); without a context current the driver ignores it all.
    /// `CELGL_FUZZ_RECURSIVE_LISTS` lifts this too, as it lifts the rule above.
    fn list_call_resolves(&self, name: u32) -> bool {
        let c = self.slot();
        RECURSIVE_LISTS.load(Ordering::Relaxed) || c == 2 || !self.compiling[c] || self.leaf_lists.contains(&name)
    }
}

/// Scratch buffers the calls read from or write into; larger than any call reads or writes.
struct Scratch {
    f: [f32; 64],
    d: [f64; 64],
    i: [i32; 64],
    u: [u32; 64],
    b: [u8; 256],
    fence: [&'static Fence; 2],
}

impl Scratch {
    /// The first `n` floats, fenced: GL may read exactly `n`.
    fn ff(&self, n: usize) -> *const f32 {
        self.fence[0].put(&self.f[..n])
    }
    fn fd(&self, n: usize) -> *const f64 {
        self.fence[0].put(&self.d[..n])
    }
    fn fi(&self, n: usize) -> *const i32 {
        self.fence[0].put(&self.i[..n])
    }
    fn fu(&self, n: usize) -> *const u32 {
        self.fence[0].put(&self.u[..n])
    }
    fn fb(&self, n: usize) -> *const c_void {
        self.fence[0].put(&self.b[..n]) as *const c_void
    }
}

/// How many values glLight*v reads for `pname` (4 for names GL rejects).
fn light_count(pname: u32) -> usize {
    match pname {
        e::SPOT_DIRECTION => 3,
        e::SPOT_EXPONENT
        | e::SPOT_CUTOFF
        | e::CONSTANT_ATTENUATION
        | e::LINEAR_ATTENUATION
        | e::QUADRATIC_ATTENUATION => 1,
        _ => 4,
    }
}

/// How many values glMaterial*v reads for `pname` (4 for names GL rejects).
fn material_count(pname: u32) -> usize {
    match pname {
        e::SHININESS => 1,
        e::COLOR_INDEXES => 3,
        _ => 4,
    }
}

/// How many values glLightModel*v reads: 4, for every pname (stock Mesa's display-list
/// compile reads four whatever the pname).
fn light_model_count(_pname: u32) -> usize {
    4
}

/// How many bytes glCallLists reads (64 when GL rejects the call).
fn call_lists_bytes(n: i32, ty: u32) -> usize {
    let size = match ty {
        e::BYTE | e::UNSIGNED_BYTE => 1,
        e::SHORT | e::UNSIGNED_SHORT | e::GL_2_BYTES => 2,
        e::GL_3_BYTES => 3,
        e::INT | e::UNSIGNED_INT | e::FLOAT | e::GL_4_BYTES => 4,
        _ => return 64,
    };
    if n < 0 {
        64
    } else {
        n as usize * size
    }
}

fn fill_f(b: &mut Bytes, s: &mut Scratch, n: usize) {
    for k in 0..n {
        s.f[k] = b.f32();
    }
    note(|| format!("values {:?}", &s.f[..n]));
}

fn fill_d(b: &mut Bytes, s: &mut Scratch, n: usize) {
    for k in 0..n {
        s.d[k] = b.f64();
    }
    note(|| format!("values {:?}", &s.d[..n]));
}

fn fill_i(b: &mut Bytes, s: &mut Scratch, n: usize) {
    for k in 0..n {
        s.i[k] = b.i32();
    }
    note(|| format!("values {:?}", &s.i[..n]));
}

/// A matrix for glLoadMatrix/glMultMatrix: any values, identity, zero (singular), a
/// projection, a scale by zero.
fn fill_matrix(b: &mut Bytes, s: &mut Scratch) {
    match b.u8() % 5 {
        0 => fill_f(b, s, 16),
        1 => {
            s.f[..16].fill(0.0);
            note(|| "zero matrix".into());
        }
        2 => {
            s.f[..16].fill(0.0);
            for k in 0..4 {
                s.f[k * 5] = b.f32();
            }
            note(|| format!("diagonal {:?}", [s.f[0], s.f[5], s.f[10], s.f[15]]));
        }
        3 => {
            s.f[..16]
                .copy_from_slice(&[1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0, -1.0, 0.0, 0.0, -2.0, 0.0]);
            note(|| "perspective".into());
        }
        _ => {
            s.f[..16].fill(0.0);
            for k in 0..4 {
                s.f[k * 5] = 1.0;
            }
            s.f[b.below(16)] = b.f32();
            note(|| format!("identity with one entry changed: {:?}", &s.f[..16]));
        }
    }
    for k in 0..16 {
        s.d[k] = s.f[k] as f64;
    }
}

fn vertex(b: &mut Bytes, s: &mut Scratch) {
    match b.u8() % 10 {
        0 => {
            let (x, y) = (b.f32(), b.f32());
            gl!(glVertex2f(x, y));
        }
        1..=3 => {
            let (x, y, z) = (b.f32(), b.f32(), b.f32());
            gl!(glVertex3f(x, y, z));
        }
        4 => {
            let (x, y, z, w) = (b.f32(), b.f32(), b.f32(), b.f32());
            gl!(glVertex4f(x, y, z, w));
        }
        5 => {
            fill_f(b, s, 3);
            gl!(glVertex3fv(s.ff(3)));
        }
        6 => {
            let (x, y, z) = (b.f64(), b.f64(), b.f64());
            gl!(glVertex3d(x, y, z));
        }
        7 => {
            let (x, y) = (b.i32(), b.i32());
            gl!(glVertex2i(x, y));
        }
        8 => {
            let (x, y, z) = (b.i32() as i16, b.i32() as i16, b.i32() as i16);
            gl!(glVertex3s(x, y, z));
        }
        _ => {
            fill_d(b, s, 4);
            gl!(glVertex4dv(s.fd(4)));
        }
    }
}

fn normal(b: &mut Bytes, s: &mut Scratch) {
    match b.u8() % 7 {
        0..=1 => {
            let (x, y, z) = (b.f32(), b.f32(), b.f32());
            gl!(glNormal3f(x, y, z));
        }
        2 => {
            fill_f(b, s, 3);
            gl!(glNormal3fv(s.ff(3)));
        }
        3 => {
            let (x, y, z) = (b.u8() as i8, b.u8() as i8, b.u8() as i8);
            gl!(glNormal3b(x, y, z));
        }
        4 => {
            let (x, y, z) = (b.f64(), b.f64(), b.f64());
            gl!(glNormal3d(x, y, z));
        }
        5 => {
            let (x, y, z) = (b.i32(), b.i32(), b.i32());
            gl!(glNormal3i(x, y, z));
        }
        _ => {
            let (x, y, z) = (b.i32() as i16, b.i32() as i16, b.i32() as i16);
            gl!(glNormal3s(x, y, z));
        }
    }
}

fn color(b: &mut Bytes, s: &mut Scratch) {
    match b.u8() % 10 {
        0..=1 => {
            let (r, g, bl) = (b.f32(), b.f32(), b.f32());
            gl!(glColor3f(r, g, bl));
        }
        2 => {
            let (r, g, bl, a) = (b.f32(), b.f32(), b.f32(), b.f32());
            gl!(glColor4f(r, g, bl, a));
        }
        3 => {
            let (r, g, bl) = (b.u8(), b.u8(), b.u8());
            gl!(glColor3ub(r, g, bl));
        }
        4 => {
            let (r, g, bl, a) = (b.u8(), b.u8(), b.u8(), b.u8());
            gl!(glColor4ub(r, g, bl, a));
        }
        5 => {
            fill_f(b, s, 4);
            gl!(glColor4fv(s.ff(4)));
        }
        6 => {
            let (r, g, bl) = (b.f64(), b.f64(), b.f64());
            gl!(glColor3d(r, g, bl));
        }
        7 => {
            let (r, g, bl, a) = (b.i32(), b.i32(), b.i32(), b.i32());
            gl!(glColor4i(r, g, bl, a));
        }
        8 => {
            let (r, g, bl) = (b.i32() as u16, b.i32() as u16, b.i32() as u16);
            gl!(glColor3us(r, g, bl));
        }
        _ => {
            let (r, g, bl, a) = (b.u8() as i8, b.u8() as i8, b.u8() as i8, b.u8() as i8);
            gl!(glColor4b(r, g, bl, a));
        }
    }
}

fn texcoord(b: &mut Bytes, s: &mut Scratch) {
    match b.u8() % 9 {
        0 => {
            let x = b.f32();
            gl!(glTexCoord1f(x));
        }
        1..=2 => {
            let (x, y) = (b.f32(), b.f32());
            gl!(glTexCoord2f(x, y));
        }
        3 => {
            let (x, y, z) = (b.f32(), b.f32(), b.f32());
            gl!(glTexCoord3f(x, y, z));
        }
        4 => {
            let (x, y, z, w) = (b.f32(), b.f32(), b.f32(), b.f32());
            gl!(glTexCoord4f(x, y, z, w));
        }
        5 => {
            fill_f(b, s, 2);
            gl!(glTexCoord2fv(s.ff(2)));
        }
        6 => {
            let (x, y) = (b.f64(), b.f64());
            gl!(glTexCoord2d(x, y));
        }
        7 => {
            let unit = tex_unit(b);
            let (x, y) = (b.f32(), b.f32());
            gl!(glMultiTexCoord2f(unit, x, y));
        }
        _ => {
            let unit = tex_unit(b);
            fill_f(b, s, 4);
            gl!(glMultiTexCoord4fv(unit, s.ff(4)));
        }
    }
}

/// A texture unit enum: mostly the first units, sometimes the high ones, past the last, or
/// anything.
fn tex_unit(b: &mut Bytes) -> u32 {
    match b.u8() % 8 {
        0..=3 => e::TEXTURE0 + b.below(2) as u32,
        4 => e::TEXTURE0 + b.below(8) as u32,
        5 => e::TEXTURE0 + 8 + b.below(40) as u32,
        6 => [0, e::TEXTURE0 - 1, e::TEXTURE0 + 31, e::TEXTURE0 + 32][b.below(4)],
        _ => b.u32(),
    }
}

/// A unit for glActiveTexture: the first 8 (those with coordinates and matrices), or values
/// GL rejects. (Stock Mesa 22.3 crashes on glActiveTexture(GL_TEXTURE0 + 42);
/// glMatrixMode(GL_TEXTURE); glLoadIdentity(): a high image unit has no texture matrix.)
fn image_unit(b: &mut Bytes) -> u32 {
    match b.u8() % 8 {
        0..=4 => e::TEXTURE0 + b.below(2) as u32,
        5 => e::TEXTURE0 + b.below(8) as u32,
        6 => [0, e::TEXTURE0 - 1, e::TEXTURE0 + 0x1000, u32::MAX][b.below(4)],
        _ => b.u32() | 0x8000_0000,
    }
}

/// A texture name: small ones (likely to meet celgl's ramps, which the driver names from 1),
/// 0, or any below 65536. (With names up to 2^32, glGenTextures ran for over 8 s inside stock
/// Mesa, no celgl frame on the stack, in long runs.)
fn tex_name(b: &mut Bytes) -> u32 {
    match b.u8() % 6 {
        0..=3 => b.below(12) as u32,
        4 => 1000 + b.below(4) as u32,
        _ => b.u32() & 0xffff,
    }
}

fn light_call(b: &mut Bytes, s: &mut Scratch) {
    let (light, pname) = (b.pick(LIGHTS), b.pick(LIGHT_PNAMES));
    match b.u8() % 4 {
        0 | 1 => {
            fill_f(b, s, 4);
            gl!(glLightfv(light, pname, s.ff(light_count(pname))));
        }
        2 => {
            let v = b.f32();
            gl!(glLightf(light, pname, v));
        }
        _ => {
            fill_i(b, s, 4);
            gl!(glLightiv(light, pname, s.fi(light_count(pname))));
        }
    }
}

fn material_call(b: &mut Bytes, s: &mut Scratch) {
    let (face, pname) = (b.pick(FACES), b.pick(MATERIAL_PNAMES));
    match b.u8() % 4 {
        0 | 1 => {
            fill_f(b, s, 4);
            gl!(glMaterialfv(face, pname, s.ff(material_count(pname))));
        }
        2 => {
            let v = b.f32();
            gl!(glMaterialf(face, pname, v));
        }
        _ => {
            fill_i(b, s, 4);
            gl!(glMaterialiv(face, pname, s.fi(material_count(pname))));
        }
    }
}

fn light_model_call(b: &mut Bytes, s: &mut Scratch) {
    let pname = b.pick(MODEL_PNAMES);
    match b.u8() % 3 {
        0 => {
            fill_f(b, s, 4);
            gl!(glLightModelfv(pname, s.ff(light_model_count(pname))));
        }
        1 => {
            let v = if pname == e::LIGHT_MODEL_COLOR_CONTROL { b.pick(COLOR_CONTROLS) as i32 } else { b.i32() };
            gl!(glLightModeli(pname, v));
        }
        _ => {
            let v = b.f32();
            gl!(glLightModelf(pname, v));
        }
    }
}

fn matrix_call(b: &mut Bytes, s: &mut Scratch) {
    match b.u8() % 12 {
        0 => gl!(glLoadIdentity()),
        1 => {
            fill_matrix(b, s);
            gl!(glLoadMatrixf(s.ff(16)));
        }
        2 => {
            fill_matrix(b, s);
            gl!(glMultMatrixf(s.ff(16)));
        }
        3 => {
            fill_matrix(b, s);
            gl!(glLoadMatrixd(s.fd(16)));
        }
        4 => {
            fill_matrix(b, s);
            gl!(glMultTransposeMatrixd(s.fd(16)));
        }
        5 => {
            let (a, x, y, z) = (b.f32(), b.f32(), b.f32(), b.f32());
            gl!(glRotatef(a, x, y, z));
        }
        6 => {
            let (a, x, y, z) = (b.f64(), b.f64(), b.f64(), b.f64());
            gl!(glRotated(a, x, y, z));
        }
        7 => {
            let (x, y, z) = (b.f32(), b.f32(), b.f32());
            gl!(glTranslatef(x, y, z));
        }
        8 => {
            let (x, y, z) = (b.f32(), b.f32(), b.f32());
            gl!(glScalef(x, y, z));
        }
        9 => {
            let (x, y, z) = (b.f64(), b.f64(), b.f64());
            gl!(glScaled(x, y, z));
        }
        10 => {
            let v: [f64; 6] = std::array::from_fn(|_| b.f64());
            gl!(glFrustum(v[0], v[1], v[2], v[3], v[4], v[5]));
        }
        _ => {
            let v: [f64; 6] = std::array::from_fn(|_| b.f64());
            gl!(glOrtho(v[0], v[1], v[2], v[3], v[4], v[5]));
        }
    }
}

fn list_call(b: &mut Bytes, s: &mut Scratch, t: &mut Touched) {
    match b.u8() % 8 {
        0 | 1 => {
            let (name, mode) = (b.pick(LIST_NAMES), b.pick(LIST_MODES));
            t.lists.push(name);
            t.set(|t, c| {
                if !t.compiling[c] {
                    // A new list (an error while one is compiling).
                    t.list_called[c] = false;
                    t.compiling_name[c] = name;
                    t.calls_in_list[c] = 0;
                    t.compile_ambiguous[c] = false;
                    t.called_in_compile[c].clear();
                } else {
                    // Either list may be the one compiling (glEndList between a compiled
                    // glBegin and glEnd ends the list in GL, not here): the lower name rules.
                    t.compiling_name[c] = t.compiling_name[c].min(name);
                    t.compile_ambiguous[c] = true;
                }
                t.compiling[c] = true;
                // Its old contents go at its glEndList: no longer known to call nothing.
                t.leaf_lists.retain(|&l| l != name);
            });
            gl!(glNewList(name, mode));
        }
        2 => {
            if t.end_list_crashes_mesa() {
                note(|| "glEnd first (stock Mesa crashes at this glEndList otherwise)".into());
                t.set(|t, c| t.begun[c] = false);
                gl!(glEnd());
            }
            t.set(|t, c| {
                if !t.begun[c] {
                    // Ended (not inside glBegin/glEnd, where glEndList is an error).
                    if t.compiling[c] && c != 2 && !t.compile_ambiguous[c] && !t.list_called[c] {
                        t.leaf_lists.push(t.compiling_name[c]);
                    }
                    t.compiling[c] = false;
                    t.list_called[c] = false;
                }
            });
            gl!(glEndList());
        }
        3 | 4 => {
            let name = b.pick(LIST_NAMES);
            if t.list_call_crashes_mesa() {
                note(|| format!("left out: glCallList({name}) (stock Mesa crashes on it here)"));
                return;
            }
            if !t.list_call_allowed(name) {
                note(|| format!("left out: glCallList({name}) (lists call only lower names, 4 times)"));
                return;
            }
            if !t.list_call_resolves(name) {
                note(|| format!("left out: glCallList({name}) (compiled, it must name a list that calls none)"));
                return;
            }
            t.list_called();
            t.set(|t, c| t.called_in_compile[c].push(name));
            gl!(glCallList(name));
        }
        5 => {
            let n = b.u8() as i32 % 8 - 1; // -1 ..= 6: at most 24 bytes read
            let ty = b.pick(CALL_LISTS_TYPES);
            for k in 0..64 {
                s.b[k] = if b.u8() < 200 { b.below(6) as u8 } else { b.u8() };
            }
            note(|| format!("names (bytes) {:?}", &s.b[..64]));
            if t.list_call_crashes_mesa() {
                note(|| "left out: glCallLists (stock Mesa crashes on it here)".into());
                return;
            }
            if !t.list_call_allowed(u32::MAX) {
                note(|| "left out: glCallLists while compiling (any name could recurse)".into());
                return;
            }
            t.list_called();
            gl!(glCallLists(n, ty, s.fb(call_lists_bytes(n, ty))));
        }
        6 => {
            let (name, range) = (b.pick(LIST_NAMES), b.u8() as i32 % 8 - 1);
            let gone = |l: u32| range > 0 && l >= name && (l - name) < range as u32;
            if t.called_in_compile[..2].iter().zip(&t.compiling).any(|(v, &on)| on && v.iter().any(|&l| gone(l))) {
                note(|| format!("left out: glDeleteLists({name}, {range}) (a list compiling calls one of them)"));
                return;
            }
            t.leaf_lists.retain(|&l| !gone(l));
            gl!(glDeleteLists(name, range));
        }
        _ => {
            let base = b.pick(&[0, 1, 2, 0xffff_fffe]);
            gl!(glListBase(base));
        }
    }
}

fn array_call(b: &mut Bytes, w: &World, s: &mut Scratch) {
    let p = |k| array_ptr(w, k) as *const c_void;
    match b.u8() % 12 {
        0 | 1 => {
            let cap = b.pick(ARRAY_CAPS);
            if b.u8() & 1 == 0 {
                gl!(glEnableClientState(cap));
            } else {
                gl!(glDisableClientState(cap));
            }
        }
        2 => {
            // A pointer of another layout into the same buffer: sizes and types GL accepts or
            // rejects, strides up to 64 bytes, offsets up to 64 bytes.
            let size = [2, 3, 4, 4, 1, 5][b.below(6)];
            let stride = [0, 0, 4, 12, 16, 32, 64, -4][b.below(8)];
            let off = b.below(17) * 4;
            let which = b.u8() % 5;
            match which {
                0 => {
                    let ty = b.pick(&[e::FLOAT, e::DOUBLE, e::SHORT, e::INT]);
                    gl!(glVertexPointer(size, ty, stride, unsafe { p(0).byte_add(off) }));
                }
                1 => {
                    let ty = b.pick(&[e::FLOAT, e::DOUBLE, e::SHORT, e::INT, e::BYTE]);
                    gl!(glNormalPointer(ty, stride, unsafe { p(1).byte_add(off) }));
                }
                2 => {
                    let ty = b.pick(&[e::FLOAT, e::UNSIGNED_BYTE, e::DOUBLE, e::UNSIGNED_SHORT, e::INT]);
                    gl!(glColorPointer(size, ty, stride, unsafe { p(2).byte_add(off) }));
                }
                3 => {
                    let unit = tex_unit(b);
                    gl!(glClientActiveTexture(unit));
                    let ty = b.pick(&[e::FLOAT, e::DOUBLE, e::SHORT]);
                    gl!(glTexCoordPointer(size, ty, stride, unsafe { p(3).byte_add(off) }));
                }
                _ => {
                    let ty = b.pick(&[e::FLOAT, e::UNSIGNED_BYTE]);
                    gl!(glSecondaryColorPointer(3, ty, stride, unsafe { p(4).byte_add(off) }));
                }
            }
        }
        3 => {
            let unit = tex_unit(b);
            gl!(glClientActiveTexture(unit));
        }
        4 => {
            // Random contents in the arrays (NaN, infinities, huge).
            let k = b.below(5);
            let at = b.below(ARRAY_BYTES / 4 - 16) * 4;
            let n = 1 + b.below(16);
            let v: Vec<f32> = (0..n).map(|_| b.f32()).collect();
            note(|| format!("array {k} at {at}: {v:?}"));
            // SAFETY: `at + 4n` is within the array (ARRAY_BYTES - 64 + 64); GL reads the
            // arrays only during the calls below, on this thread.
            unsafe { std::ptr::copy_nonoverlapping(v.as_ptr() as *const u8, array_ptr(w, k).add(at), n * 4) };
        }
        5 | 6 => {
            let mode = b.pick(PRIMS);
            let first = b.below(N) as i32;
            let count = if b.u8() < 250 { b.below(N - first as usize + 1) as i32 } else { -1 };
            gl!(glDrawArrays(mode, first, count));
        }
        7 | 8 => {
            let mode = b.pick(PRIMS);
            let count = b.below(65) as i32;
            let ty = b.pick(&[e::UNSIGNED_SHORT, e::UNSIGNED_BYTE, e::UNSIGNED_INT]);
            let idx = indices(b, s, count as usize, ty);
            gl!(glDrawElements(mode, count, ty, idx));
        }
        9 => {
            let mode = b.pick(PRIMS);
            let count = b.below(33) as i32;
            let idx = indices(b, s, count as usize, e::UNSIGNED_INT);
            let (lo, hi) = (0u32, (N - 1) as u32);
            gl!(glDrawRangeElements(mode, lo, hi, count, e::UNSIGNED_INT, idx));
        }
        10 => {
            let format = b.pick(INTERLEAVED);
            let stride = [0, 0, 64][b.below(3)];
            gl!(glInterleavedArrays(format, stride, p(8)));
        }
        _ => {
            let mode = b.pick(PRIMS);
            let drawcount = b.below(4) as i32;
            for k in 0..drawcount as usize {
                let first = b.below(N);
                s.i[k] = first as i32;
                s.i[8 + k] = b.below(N - first + 1) as i32;
            }
            note(|| format!("firsts {:?} counts {:?}", &s.i[..4], &s.i[8..12]));
            let n = drawcount as usize;
            let (firsts, counts) = (s.fence[0].put(&s.i[..n]), s.fence[1].put(&s.i[8..8 + n]));
            gl!(glMultiDrawArrays(mode, firsts, counts, drawcount));
        }
    }
}

/// `count` indices below N of type `ty`, fenced.
fn indices(b: &mut Bytes, s: &mut Scratch, count: usize, ty: u32) -> *const c_void {
    let v: Vec<u32> = (0..count).map(|_| b.below(N) as u32).collect();
    note(|| format!("indices {v:?}"));
    match ty {
        e::UNSIGNED_BYTE => s.fence[0].put(&v.iter().map(|&x| x as u8).collect::<Vec<_>>()) as *const c_void,
        e::UNSIGNED_SHORT => s.fence[0].put(&v.iter().map(|&x| x as u16).collect::<Vec<_>>()) as *const c_void,
        _ => s.fence[0].put(&v) as *const c_void,
    }
}

fn texture_call(b: &mut Bytes, s: &mut Scratch, t: &mut Touched) {
    match b.u8() % 10 {
        0 | 1 => {
            let unit = image_unit(b);
            gl!(glActiveTexture(unit));
        }
        2 | 3 => {
            let (target, name) = (b.pick(TEX_TARGETS), tex_name(b));
            t.textures.push(name);
            gl!(glBindTexture(target, name));
        }
        4 => {
            let n = b.below(6) as i32;
            for k in 0..n as usize {
                s.u[k] = tex_name(b);
            }
            note(|| format!("names {:?}", &s.u[..n as usize]));
            gl!(glDeleteTextures(n, s.fu(n as usize)));
        }
        5 => {
            let n = b.below(4) as i32;
            gl!(glGenTextures(n, s.u.as_mut_ptr()));
            t.textures.extend_from_slice(&s.u[..n as usize]);
        }
        6 => {
            // A small complete texture on the bound 2D (or 1D) texture.
            let (wd, ht) = ([1, 2, 4][b.below(3)], [1, 2, 4][b.below(3)]);
            for k in 0..64 {
                s.b[k] = b.u8();
            }
            if b.u8() & 1 == 0 {
                let px = s.fb(wd as usize * ht as usize * 4);
                gl!(glTexImage2D(e::TEXTURE_2D, 0, e::RGBA as i32, wd, ht, 0, e::RGBA, e::UNSIGNED_BYTE, px));
                gl!(glTexParameteri(e::TEXTURE_2D, e::TEXTURE_MIN_FILTER, e::NEAREST as i32));
            } else {
                let px = s.fb(wd as usize * 4);
                gl!(glTexImage1D(e::TEXTURE_1D, 0, e::RGBA as i32, wd, 0, e::RGBA, e::UNSIGNED_BYTE, px));
                gl!(glTexParameteri(e::TEXTURE_1D, e::TEXTURE_MIN_FILTER, e::NEAREST as i32));
            }
        }
        7 => {
            let mode = b.pick(TEX_ENV_MODES) as i32;
            gl!(glTexEnvi(e::TEXTURE_ENV, e::TEXTURE_ENV_MODE, mode));
        }
        8 => {
            let (coord, mode) = (b.pick(COORDS), b.pick(TEXGEN_MODES) as i32);
            gl!(glTexGeni(coord, e::TEXTURE_GEN_MODE, mode));
        }
        _ => {
            let coord = b.pick(COORDS);
            let pname = [e::OBJECT_PLANE, e::EYE_PLANE][b.below(2)];
            fill_f(b, s, 4);
            gl!(glTexGenfv(coord, pname, s.ff(4)));
        }
    }
}

fn fog_call(b: &mut Bytes, s: &mut Scratch) {
    match b.u8() % 4 {
        0 => {
            let m = b.pick(FOG_MODES) as i32;
            gl!(glFogi(e::FOG_MODE, m));
        }
        1 => {
            let pname = [e::FOG_DENSITY, e::FOG_START, e::FOG_END][b.below(3)];
            let v = b.f32();
            gl!(glFogf(pname, v));
        }
        2 => {
            fill_f(b, s, 4);
            gl!(glFogfv(e::FOG_COLOR, s.ff(4)));
        }
        _ => {
            let src = b.pick(FOG_SOURCES) as i32;
            gl!(glFogi(e::FOG_COORD_SRC, src));
        }
    }
}

fn query_call(b: &mut Bytes, s: &mut Scratch) {
    match b.u8() % 8 {
        0 | 1 => {
            gl!(glGetError());
        }
        2 => {
            let pname = b.pick(GET_PNAMES);
            gl!(glGetFloatv(pname, s.f.as_mut_ptr()));
        }
        3 => {
            let pname = b.pick(GET_PNAMES);
            gl!(glGetIntegerv(pname, s.i.as_mut_ptr()));
        }
        4 => {
            let (light, pname) = (b.pick(LIGHTS), b.pick(GET_LIGHT_PNAMES));
            gl!(glGetLightfv(light, pname, s.f.as_mut_ptr()));
        }
        5 => {
            let (face, pname) = (b.pick(FACES), b.pick(GET_MATERIAL_PNAMES));
            gl!(glGetMaterialfv(face, pname, s.f.as_mut_ptr()));
        }
        6 => {
            let cap = b.pick(CAPS);
            gl!(glIsEnabled(cap));
        }
        _ => {
            let name = tex_name(b);
            gl!(glIsTexture(name));
        }
    }
}

fn op(b: &mut Bytes, w: &World, s: &mut Scratch, t: &mut Touched) {
    match b.u8() % 40 {
        0..=2 => {
            let mode = b.pick(PRIMS);
            if t.compiling[t.slot()] && t.list_called[t.slot()] {
                // Stock Mesa crashes at glEndList after a glBegin compiled into a list after
                // a glCallList, even with its glEnd (an invalid mode, GL_COMPILE_AND_EXECUTE).
                note(|| format!("left out: glBegin({mode:#x}) (stock Mesa crashes on it here)"));
                return;
            }
            t.set(|t, c| t.begun[c] = true);
            gl!(glBegin(mode));
        }
        3..=4 => {
            t.set(|t, c| t.begun[c] = false);
            gl!(glEnd());
        }
        5..=10 => vertex(b, s),
        11..=13 => normal(b, s),
        14 => color(b, s),
        15 => texcoord(b, s),
        16..=17 => {
            let cap = b.pick(CAPS);
            gl!(glEnable(cap));
        }
        18 => {
            let cap = b.pick(CAPS);
            gl!(glDisable(cap));
        }
        19 => light_call(b, s),
        20 => material_call(b, s),
        21 => light_model_call(b, s),
        22 => {
            let (face, mode) = (b.pick(FACES), b.pick(CM_MODES));
            gl!(glColorMaterial(face, mode));
        }
        23 => {
            let mode = b.pick(MATRIX_MODES);
            gl!(glMatrixMode(mode));
        }
        24 => matrix_call(b, s),
        25 => {
            // Pushes, sometimes past the stack's depth.
            let n = if b.u8() < 240 { 1 } else { 1 + b.below(40) };
            for _ in 0..n {
                gl!(glPushMatrix());
            }
        }
        26 => {
            let n = if b.u8() < 240 { 1 } else { 1 + b.below(40) };
            for _ in 0..n {
                gl!(glPopMatrix());
            }
        }
        27 => {
            let n = if b.u8() < 240 { 1 } else { 1 + b.below(20) };
            let mask = b.pick(MASKS);
            for _ in 0..n {
                gl!(glPushAttrib(mask));
            }
        }
        28 => {
            let n = if b.u8() < 240 { 1 } else { 1 + b.below(20) };
            for _ in 0..n {
                gl!(glPopAttrib());
            }
        }
        29 => {
            if b.u8() & 1 == 0 {
                let mask = b.pick(CLIENT_MASKS);
                gl!(glPushClientAttrib(mask));
            } else {
                gl!(glPopClientAttrib());
            }
        }
        30..=31 => list_call(b, s, t),
        32..=33 => array_call(b, w, s),
        34 => match b.u8() % 4 {
            0 => {
                let m = b.pick(SHADE_MODELS);
                gl!(glShadeModel(m));
            }
            1 => {
                let (face, mode) = (b.pick(FACES), b.pick(POLYGON_MODES));
                gl!(glPolygonMode(face, mode));
            }
            2 => {
                let face = b.pick(FACES);
                gl!(glCullFace(face));
            }
            _ => {
                let ff = b.pick(&[e::CCW, e::CW]);
                gl!(glFrontFace(ff));
            }
        },
        35 => texture_call(b, s, t),
        36 => fog_call(b, s),
        37 => query_call(b, s),
        38 => match b.u8() % 6 {
            0 => gl!(glFinish()),
            1 => gl!(glFlush()),
            2 => gl!(glClear(e::COLOR_BUFFER_BIT | e::DEPTH_BUFFER_BIT)),
            3 => {
                let v: [f32; 4] = std::array::from_fn(|_| b.f32());
                gl!(glRectf(v[0], v[1], v[2], v[3]));
            }
            4 => {
                let i = b.below(N) as i32;
                gl!(glArrayElement(i));
            }
            _ => {
                let prog = [0, 1, 7, 0xffff][b.below(4)];
                gl!(glUseProgram(prog));
            }
        },
        _ => {
            // Context switches: the other context (sharing lists), none, this one again.
            match b.u8() % 4 {
                0 | 1 => {
                    t.second_context = true;
                    t.cur = Some(1);
                    make_current(w, 1);
                }
                2 => {
                    t.cur = None;
                    t.released = true;
                    let none = std::ptr::null_mut::<c_void>();
                    gl!(OSMesaMakeCurrent(none, none, 0, 0, 0));
                }
                _ => {
                    t.cur = Some(0);
                    make_current(w, 0);
                }
            }
        }
    }
}

/// Puts the current context back to GL's defaults, as far as the stream can change them.
fn reset(w: &World, t: &Touched) {
    gl!(glEnd());
    gl!(glEndList());
    gl!(glEnd());
    for _ in 0..20 {
        gl!(glPopAttrib());
        gl!(glPopClientAttrib());
    }
    for u in (0..UNITS).rev() {
        gl!(glActiveTexture(e::TEXTURE0 + u));
        gl!(glMatrixMode(e::TEXTURE));
        for _ in 0..12 {
            gl!(glPopMatrix());
        }
        gl!(glLoadIdentity());
        for &cap in UNIT_CAPS {
            gl!(glDisable(cap));
        }
        for target in [e::TEXTURE_1D, e::TEXTURE_2D, e::TEXTURE_3D, e::TEXTURE_CUBE_MAP] {
            gl!(glBindTexture(target, 0));
        }
        gl!(glTexEnvi(e::TEXTURE_ENV, e::TEXTURE_ENV_MODE, e::MODULATE as i32));
        for coord in [e::S, e::T, e::R, e::Q] {
            gl!(glTexGeni(coord, e::TEXTURE_GEN_MODE, e::EYE_LINEAR as i32));
        }
        gl!(glMultiTexCoord4f(e::TEXTURE0 + u, 0.0, 0.0, 0.0, 1.0));
    }
    for mode in [e::PROJECTION, e::MODELVIEW] {
        gl!(glMatrixMode(mode));
        for _ in 0..34 {
            gl!(glPopMatrix());
        }
        gl!(glLoadIdentity());
    }
    for &cap in RESET_CAPS {
        gl!(glDisable(cap));
    }
    for &cap in &ARRAY_CAPS[..ARRAY_CAPS.len() - 1] {
        for u in 0..UNITS {
            gl!(glClientActiveTexture(e::TEXTURE0 + u));
            gl!(glDisableClientState(cap));
        }
    }
    default_pointers(w);
    // Lights, materials, the light model and colour material at their defaults.
    let f = |v: [f32; 4]| v;
    for l in 0..8 {
        let light = e::LIGHT0 + l;
        gl!(glDisable(light));
        let bright = if l == 0 { [1.0; 4] } else { [0.0, 0.0, 0.0, 1.0] };
        for (pname, v) in [
            (e::AMBIENT, f([0.0, 0.0, 0.0, 1.0])),
            (e::DIFFUSE, bright),
            (e::SPECULAR, bright),
            (e::POSITION, [0.0, 0.0, 1.0, 0.0]),
            (e::SPOT_DIRECTION, [0.0, 0.0, -1.0, 0.0]),
        ] {
            gl!(glLightfv(light, pname, v.as_ptr()));
        }
        for (pname, v) in [
            (e::SPOT_EXPONENT, 0.0),
            (e::SPOT_CUTOFF, 180.0),
            (e::CONSTANT_ATTENUATION, 1.0),
            (e::LINEAR_ATTENUATION, 0.0),
            (e::QUADRATIC_ATTENUATION, 0.0),
        ] {
            gl!(glLightf(light, pname, v));
        }
    }
    for (pname, v) in [
        (e::AMBIENT, [0.2, 0.2, 0.2, 1.0]),
        (e::DIFFUSE, [0.8, 0.8, 0.8, 1.0]),
        (e::SPECULAR, [0.0, 0.0, 0.0, 1.0]),
        (e::EMISSION, [0.0, 0.0, 0.0, 1.0]),
    ] {
        gl!(glMaterialfv(e::FRONT_AND_BACK, pname, v.as_ptr()));
    }
    gl!(glMaterialf(e::FRONT_AND_BACK, e::SHININESS, 0.0));
    let ambient = [0.2f32, 0.2, 0.2, 1.0];
    gl!(glLightModelfv(e::LIGHT_MODEL_AMBIENT, ambient.as_ptr()));
    gl!(glLightModeli(e::LIGHT_MODEL_TWO_SIDE, 0));
    gl!(glLightModeli(e::LIGHT_MODEL_LOCAL_VIEWER, 0));
    gl!(glLightModeli(e::LIGHT_MODEL_COLOR_CONTROL, e::SINGLE_COLOR as i32));
    gl!(glColorMaterial(e::FRONT_AND_BACK, e::AMBIENT_AND_DIFFUSE));
    gl!(glShadeModel(e::SMOOTH));
    gl!(glPolygonMode(e::FRONT_AND_BACK, e::FILL));
    gl!(glCullFace(e::BACK));
    gl!(glFrontFace(e::CCW));
    gl!(glFogi(e::FOG_MODE, e::EXP as i32));
    gl!(glFogf(e::FOG_DENSITY, 1.0));
    gl!(glFogf(e::FOG_START, 0.0));
    gl!(glFogf(e::FOG_END, 1.0));
    gl!(glFogi(e::FOG_COORD_SRC, e::FRAGMENT_DEPTH as i32));
    gl!(glListBase(0));
    gl!(glUseProgram(0));
    gl!(glColor4f(1.0, 1.0, 1.0, 1.0));
    gl!(glNormal3f(0.0, 0.0, 1.0));
    gl!(glTexCoord4f(0.0, 0.0, 0.0, 1.0));
    gl!(glActiveTexture(e::TEXTURE0));
    gl!(glClientActiveTexture(e::TEXTURE0));
    // What the input created.
    for &name in &t.lists {
        gl!(glDeleteLists(name, 1));
    }
    gl!(glDeleteLists(1, 8));
    let textures: Vec<u32> = t.textures.iter().copied().filter(|&n| n != 0).collect();
    if !textures.is_empty() {
        let n = textures.len() as i32;
        gl!(glDeleteTextures(n, textures.as_ptr()));
    }
    gl!(glFinish());
    for _ in 0..64 {
        if gl!(glGetError()) == e::NO_ERROR {
            break;
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let w = world();
    // CELGL_FUZZ_LAST=PATH: each input written there before it runs, for a crash whose
    // handler cannot write the artifact (a heap corrupted under libc_malloc_debug hangs it).
    if let Some(path) = last_input_path() {
        let _ = std::fs::write(path, data);
    }
    STARTED_MS.store(now_ms(), Ordering::Relaxed);
    // SAFETY: the arrays are the harness's, written only here and in array_call.
    for &a in &w.arrays {
        unsafe { std::ptr::copy_nonoverlapping(w.pristine.as_ptr(), a as *mut u8, ARRAY_BYTES) };
    }
    make_current(w, 0);
    for _ in 0..8 {
        if gl!(glGetError()) == e::NO_ERROR {
            break;
        }
    }
    let mut s =
        Scratch { f: [0.0; 64], d: [0.0; 64], i: [0; 64], u: [0; 64], b: [0; 256], fence: [&w.fence[0], &w.fence[1]] };
    let mut t = Touched { cur: Some(0), ..Touched::default() };
    let mut b = Bytes { d: data, i: 0 };
    let mut ops = 0;
    while !b.done() && ops < MAX_OPS {
        op(&mut b, w, &mut s, &mut t);
        ops += 1;
    }
    if t.released {
        // What celgl followed with no context current: the list (and primitive) ended, the
        // input's lists deleted.
        let none = std::ptr::null_mut::<c_void>();
        gl!(OSMesaMakeCurrent(none, none, 0, 0, 0));
        gl!(glEnd());
        gl!(glEndList());
        for &name in &t.lists {
            gl!(glDeleteLists(name, 1));
        }
        gl!(glDeleteLists(1, 8));
    }
    if t.second_context {
        make_current(w, 1);
        reset(w, &t);
    }
    make_current(w, 0);
    reset(w, &t);
    note(|| "end of input".into());
    STARTED_MS.store(0, Ordering::Relaxed);
});
