//! The viewer's window (winit + glutin, GLX on X11) and its drawing: the tutorial's way, legacy
//! immediate mode compiled once into display lists (one per material, its glMaterial colours
//! inside), called each frame under a fixed light. Mouse: orbit, pan, zoom; keys rewrite the
//! settings file the shim reads.

use super::gl::Gl;
use super::live::Live;
use crate::cli::ViewArgs;
use celgl::gl as c;
use celgl_launcher::model::Model;
use glutin::config::{Config, ConfigTemplateBuilder, GlConfig};
use glutin::context::{ContextApi, ContextAttributesBuilder, PossiblyCurrentContext, Version};
use glutin::display::{GetGlDisplay, GlDisplay};
use glutin::prelude::{GlSurface, NotCurrentGlContext};
use glutin::surface::{Surface, SwapInterval, WindowSurface};
use glutin_winit::{DisplayBuilder, GlWindow};
use raw_window_handle::HasWindowHandle;
use std::num::NonZeroU32;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

/// Keys a `--keys` script may press.
pub const SCRIPT_KEYS: &[&str] = &["s", "m", "o", "b", "h", "l", "r", "up", "down"];

/// Light directions (eye space, towards the light) the `l` key steps through.
const LIGHTS: &[[f32; 3]] = &[[0.4, 0.6, 1.0], [-0.8, 0.5, 0.6], [0.0, 1.0, 0.2], [1.0, -0.3, 0.5]];
/// Triangles per glBegin/glEnd inside a list.
const CHUNK: usize = 1 << 16;

/// The camera: orbit angles, distance, pan.
#[derive(Clone, Copy, PartialEq)]
struct Camera {
    yaw: f32,
    pitch: f32,
    dist: f32,
    pan: [f32; 2],
}

impl Default for Camera {
    fn default() -> Camera {
        Camera { yaw: 20.0, pitch: 25.0, dist: 3.2, pan: [0.0, 0.0] }
    }
}

/// What this window process is: alone, or one side of `celgl view --split` (the cel-shaded
/// side leads: it takes the input and writes its camera to a file the stock side follows).
#[derive(Clone, Copy, PartialEq)]
pub enum Role {
    Solo,
    Lead,
    Follow,
}

/// The camera file of a split view: "yaw pitch dist pan_x pan_y light", written whole
/// through a rename; the follower reads it when its inode, size or time changed.
struct CameraFile {
    path: PathBuf,
    stamp: Option<(u64, u64, i64, i64)>,
    written: Option<(Camera, usize)>,
}

impl CameraFile {
    fn write(&mut self, cam: Camera, light: usize) {
        if self.written == Some((cam, light)) {
            return;
        }
        self.written = Some((cam, light));
        let text = format!("{} {} {} {} {} {light}\n", cam.yaw, cam.pitch, cam.dist, cam.pan[0], cam.pan[1]);
        let tmp = self.path.with_extension("tmp");
        let _ = std::fs::write(&tmp, text).and_then(|_| std::fs::rename(&tmp, &self.path));
    }

    fn read(&mut self) -> Option<(Camera, usize)> {
        use std::os::unix::fs::MetadataExt;
        let m = std::fs::metadata(&self.path).ok()?;
        let stamp = Some((m.ino(), m.size(), m.mtime(), m.mtime_nsec()));
        if stamp == self.stamp {
            return None;
        }
        self.stamp = stamp;
        let text = std::fs::read_to_string(&self.path).ok()?;
        let v: Vec<f32> = text.split_whitespace().filter_map(|t| t.parse().ok()).collect();
        if v.len() != 6 {
            return None;
        }
        let cam = Camera { yaw: v[0], pitch: v[1], dist: v[2], pan: [v[3], v[4]] };
        Some((cam, (v[5] as usize).min(LIGHTS.len() - 1)))
    }
}

struct Gfx {
    window: Window,
    surface: Surface<WindowSurface>,
    context: PossiblyCurrentContext,
    gl: Gl,
    lists: Vec<u32>,
    /// Display lists of the X font's glyphs 32..127 for the legend (glXUseXFont), and the
    /// font's advance (its space may draw as an empty list), if any.
    font: Option<(u32, f32)>,
}

/// The legend's font: the X server's "fixed" font as bitmaps in display lists (glXUseXFont),
/// the classic GLX way. None where the server has no such font or GLX lacks the function.
fn x_font(window: &Window, display: &glutin::display::Display, gl: &Gl) -> Option<(u32, f32)> {
    use raw_window_handle::{HasDisplayHandle, RawDisplayHandle};
    let RawDisplayHandle::Xlib(h) = window.display_handle().ok()?.as_raw() else { return None };
    let dpy = h.display?.as_ptr() as *mut x11_dl::xlib::Display;
    let xlib = x11_dl::xlib::Xlib::open().ok()?;
    let use_x_font = display.get_proc_address(c"glXUseXFont");
    if use_x_font.is_null() {
        return None;
    }
    // SAFETY: glXUseXFont's C signature (GLX 1.4 spec, 3.3.10); the pointer came from
    // glXGetProcAddress for that name.
    let use_x_font: unsafe extern "C" fn(u64, i32, i32, i32) =
        unsafe { std::mem::transmute::<*const std::ffi::c_void, unsafe extern "C" fn(u64, i32, i32, i32)>(use_x_font) };
    // SAFETY: dpy is the live display connection of this window; the name is NUL-terminated;
    // XListFonts is asked first so that XLoadFont never fails (an X error would be fatal);
    // the list it returns is freed. The GL calls run on the current context.
    unsafe {
        let mut n = 0;
        let names = (xlib.XListFonts)(dpy, c"fixed".as_ptr(), 1, &mut n);
        if names.is_null() {
            return None;
        }
        (xlib.XFreeFontNames)(names);
        if n < 1 {
            return None;
        }
        let font = (xlib.XLoadFont)(dpy, c"fixed".as_ptr());
        let info = (xlib.XQueryFont)(dpy, font);
        let advance = if info.is_null() { 6.0 } else { (*info).max_bounds.width.max(1) as f32 };
        if !info.is_null() {
            (xlib.XFreeFontInfo)(std::ptr::null_mut(), info, 1);
        }
        let base = (gl.gen_lists)(96);
        if base == 0 {
            (xlib.XUnloadFont)(dpy, font);
            return None;
        }
        use_x_font(font, 32, 96, base as i32);
        (xlib.XUnloadFont)(dpy, font);
        Some((base, advance))
    }
}

struct App {
    args: ViewArgs,
    model: Option<Model>,
    gfx: Option<Gfx>,
    error: Option<String>,
    live: Live,
    camera: Camera,
    light: usize,
    size: (u32, u32),
    cursor: (f64, f64),
    dragging: Option<MouseButton>,
    frames: u64,
    /// Frame times since the title last changed.
    times: Vec<Duration>,
    title_at: Instant,
    last_frame: Option<Instant>,
    /// All frame times after the first, for the line printed at the end.
    total: (Duration, u64),
    role: Role,
    camera_file: Option<CameraFile>,
    position: Option<(i32, i32)>,
}

fn pick_config(configs: Box<dyn Iterator<Item = Config> + '_>) -> Config {
    // A depth buffer and no multisampling (the bands' edges stay as the shim draws them).
    configs
        .max_by_key(|c| ((c.depth_size() >= 16) as u8, (c.num_samples() == 0) as u8, c.depth_size().min(24)))
        .expect("the display offers no GL configuration")
}

impl Gfx {
    fn new(el: &ActiveEventLoop, args: &ViewArgs, model: &Model, at: Option<(i32, i32)>) -> Result<Gfx, String> {
        let (w, h) = args.size;
        let mut attrs = Window::default_attributes()
            .with_title(format!("celgl view: {}", model.name))
            .with_inner_size(winit::dpi::PhysicalSize::new(w, h));
        if let Some((x, y)) = at {
            attrs = attrs.with_position(winit::dpi::PhysicalPosition::new(x, y));
        }
        let template = ConfigTemplateBuilder::new().with_depth_size(24);
        let (window, config) = DisplayBuilder::new()
            .with_window_attributes(Some(attrs))
            .build(el, template, pick_config)
            .map_err(|e| format!("cannot open a GL window: {e}"))?;
        let window = window.ok_or("cannot open a window")?;
        let handle = window.window_handle().map_err(|e| format!("no window handle: {e}"))?.as_raw();
        let display = config.display();
        let legacy = ContextAttributesBuilder::new()
            .with_context_api(ContextApi::OpenGl(Some(Version::new(2, 1))))
            .build(Some(handle));
        let any = ContextAttributesBuilder::new().build(Some(handle));
        // SAFETY: the config comes from this display and the handle from a live window.
        let not_current = unsafe { display.create_context(&config, &legacy) }
            .or_else(|_| unsafe { display.create_context(&config, &any) })
            .map_err(|e| format!("cannot make a GL context: {e}"))?;
        let sattrs =
            window.build_surface_attributes(Default::default()).map_err(|e| format!("no window handle: {e}"))?;
        // SAFETY: the surface attributes name the live window built for this config.
        let surface = unsafe { display.create_window_surface(&config, &sattrs) }
            .map_err(|e| format!("cannot make a GL surface: {e}"))?;
        let context =
            not_current.make_current(&surface).map_err(|e| format!("cannot make the GL context current: {e}"))?;
        // Scripted runs (--frames) draw as fast as they can; people get the display's rate.
        let interval = if args.frames.is_some() { SwapInterval::DontWait } else { SwapInterval::Wait(NonZeroU32::MIN) };
        let _ = surface.set_swap_interval(&context, interval);
        let gl = Gl::load(|name| display.get_proc_address(name))?;
        let lists = compile(&gl, model);
        let font = if args.no_legend { None } else { x_font(&window, &display, &gl) };
        Ok(Gfx { window, surface, context, gl, lists, font })
    }
}

/// Compiles the model into display lists once: per material, its glMaterial colours and its
/// triangles in immediate mode. Progress on stderr for big models.
fn compile(gl: &Gl, model: &Model) -> Vec<u32> {
    let mut progress = celgl_launcher::model::Progress::new(
        "compiling display lists",
        // Progress counts triangles; shown from about 150,000 (the 4 MiB threshold over 28).
        model.triangles as u64 * 28,
        true,
    );
    let mut done = 0u64;
    let mut lists = Vec::new();
    // SAFETY (every block below): the functions were loaded from the current context's GL, the
    // pointers passed point at arrays of the length GL reads (4 floats for colours, 3 for
    // normals and vertices), alive for the call.
    unsafe {
        (gl.enable)(c::DEPTH_TEST);
        (gl.enable)(c::LIGHTING);
        (gl.enable)(c::LIGHT0);
        (gl.shade_model)(c::SMOOTH);
        (gl.light_modelfv)(c::LIGHT_MODEL_AMBIENT, [0.2f32, 0.2, 0.2, 1.0].as_ptr());
        // Some light in the shadow band: ambient from the light as well.
        (gl.lightfv)(c::LIGHT0, c::AMBIENT, [0.3f32, 0.3, 0.3, 1.0].as_ptr());
    }
    for g in &model.groups {
        let m = &model.materials[g.material];
        // SAFETY: as above.
        let list = unsafe { (gl.gen_lists)(1) };
        if list == 0 {
            eprintln!("celgl view: glGenLists failed; drawing nothing");
            break;
        }
        // SAFETY: as above.
        unsafe {
            (gl.new_list)(list, c::COMPILE);
            (gl.materialfv)(c::FRONT_AND_BACK, c::AMBIENT, m.ambient.as_ptr());
            (gl.materialfv)(c::FRONT_AND_BACK, c::DIFFUSE, m.diffuse.as_ptr());
            (gl.materialfv)(c::FRONT_AND_BACK, c::SPECULAR, m.specular.as_ptr());
            (gl.materialf)(c::FRONT_AND_BACK, c::SHININESS, m.shininess);
        }
        for (pos, nrm) in g.positions.chunks(CHUNK * 3).zip(g.normals.chunks(CHUNK * 3)) {
            // SAFETY: as above.
            unsafe {
                (gl.begin)(c::TRIANGLES);
                for (p, n) in pos.iter().zip(nrm) {
                    (gl.normal3fv)(n.as_ptr());
                    (gl.vertex3fv)(p.as_ptr());
                }
                (gl.end)();
            }
            done += (pos.len() / 3) as u64 * 28;
            progress.at(done);
        }
        // SAFETY: as above.
        unsafe { (gl.end_list)() };
        lists.push(list);
    }
    progress.done();
    // SAFETY: as above.
    let err = unsafe { (gl.get_error)() };
    if err != 0 {
        eprintln!("celgl view: GL error 0x{err:04x} while compiling the lists");
    }
    lists
}

impl App {
    fn draw(&mut self) {
        let Some(g) = &self.gfx else { return };
        let gl = &g.gl;
        let (w, h) = (self.size.0.max(1), self.size.1.max(1));
        let cam = self.camera;
        let l = LIGHTS[self.light];
        let aspect = w as f64 / h as f64;
        let (near, far) = (0.1f64, 50.0f64);
        let t = (20f64).to_radians().tan() * near;
        // SAFETY: functions of the current context's GL; the pointers point at 4 floats.
        unsafe {
            (gl.viewport)(0, 0, w as i32, h as i32);
            (gl.clear_color)(0.94, 0.94, 0.9, 1.0);
            (gl.clear)(c::COLOR_BUFFER_BIT | c::DEPTH_BUFFER_BIT);
            (gl.matrix_mode)(c::PROJECTION);
            (gl.load_identity)();
            (gl.frustum)(-t * aspect, t * aspect, -t, t, near, far);
            (gl.matrix_mode)(c::MODELVIEW);
            (gl.load_identity)();
            // A directional light fixed to the eye.
            (gl.lightfv)(c::LIGHT0, c::POSITION, [l[0], l[1], l[2], 0.0].as_ptr());
            (gl.translatef)(cam.pan[0], cam.pan[1], -cam.dist);
            (gl.rotatef)(cam.pitch, 1.0, 0.0, 0.0);
            (gl.rotatef)(cam.yaw, 0.0, 1.0, 0.0);
            for &list in &g.lists {
                (gl.call_list)(list);
            }
        }
        if let Some((base, advance)) = g.font {
            let lines = self.legend_lines();
            // SAFETY: as above; each line is ASCII text of the given length, and the font's
            // lists cover 32..127 from `base`.
            unsafe {
                (gl.push_attrib)(c::ENABLE_BIT | c::CURRENT_BIT | c::LIST_BIT);
                (gl.disable)(c::LIGHTING);
                (gl.disable)(c::DEPTH_TEST);
                (gl.matrix_mode)(c::PROJECTION);
                (gl.load_identity)();
                (gl.ortho)(0.0, w as f64, 0.0, h as f64, -1.0, 1.0);
                (gl.matrix_mode)(c::MODELVIEW);
                (gl.load_identity)();
                (gl.color3f)(0.25, 0.25, 0.25);
                (gl.list_base)(base - 32);
                for (i, l) in lines.iter().enumerate() {
                    (gl.raster_pos2i)(6, h as i32 - 14 * (i as i32 + 1));
                    // Word by word, a space as a bare advance of the raster position.
                    for (k, word) in l.split(' ').enumerate() {
                        if k > 0 {
                            (gl.bitmap)(0, 0, 0.0, 0.0, advance, 0.0, std::ptr::null());
                        }
                        (gl.call_lists)(word.len() as i32, c::UNSIGNED_BYTE, word.as_ptr().cast());
                    }
                }
                (gl.pop_attrib)();
            }
        }
        if let Err(e) = g.surface.swap_buffers(&g.context) {
            eprintln!("celgl view: swap failed: {e}");
        }
    }

    /// The legend's lines: the keys and the settings now (ASCII, for the X font).
    fn legend_lines(&self) -> Vec<String> {
        let ascii =
            |s: String| s.chars().map(|c| if c.is_ascii() && !c.is_ascii_control() { c } else { '-' }).collect();
        if self.role == Role::Follow {
            return vec!["stock: follows the cel-shaded window".into()];
        }
        vec![
            ascii(format!("keys: {}", self.live.legend())),
            "l light, r reset, q quit; drag: orbit (left), pan (right); wheel: zoom".into(),
            ascii(self.live.summary()),
        ]
    }

    fn update_title(&mut self) {
        let Some(g) = &self.gfx else { return };
        if self.times.is_empty() || self.title_at.elapsed() < Duration::from_millis(500) {
            return;
        }
        let mean = self.times.iter().sum::<Duration>().as_secs_f64() / self.times.len() as f64;
        let name = self.model.as_ref().map(|m| m.name.as_str()).unwrap_or("");
        let what = if self.role == Role::Follow {
            "stock (follows the cel-shaded window)".to_string()
        } else {
            self.live.summary()
        };
        g.window.set_title(&format!("celgl view: {name} · {:.2} ms/frame · {what}", mean * 1e3));
        self.times.clear();
        self.title_at = Instant::now();
    }

    /// A key, typed or scripted. The stock side of a split view takes only q and Escape.
    fn key(&mut self, k: &str, el: &ActiveEventLoop) {
        if self.role == Role::Follow && k != "q" && k != "escape" {
            return;
        }
        let changed = match k {
            "l" => {
                self.light = (self.light + 1) % LIGHTS.len();
                false
            }
            "r" => {
                self.camera = Camera::default();
                false
            }
            "q" | "escape" => {
                el.exit();
                false
            }
            _ => self.live.press(k),
        };
        if changed {
            self.live.write();
            eprintln!("celgl view: {}", self.live.summary());
        }
        // The title shows the new settings at once.
        self.title_at = Instant::now() - Duration::from_secs(1);
        self.update_title();
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, el: &ActiveEventLoop) {
        if self.gfx.is_some() {
            return;
        }
        let Some(model) = &self.model else { return };
        match Gfx::new(el, &self.args, model, self.position) {
            Ok(g) => {
                self.size = g.window.inner_size().into();
                self.gfx = Some(g);
                // The lists hold the geometry now.
                if let Some(m) = self.model.as_mut() {
                    m.groups.clear();
                }
            }
            Err(e) => {
                self.error = Some(e);
                el.exit();
            }
        }
    }

    fn window_event(&mut self, el: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        match event {
            WindowEvent::CloseRequested => el.exit(),
            WindowEvent::Resized(s) => {
                self.size = (s.width, s.height);
                if let Some(g) = &self.gfx {
                    g.window.resize_surface(&g.surface, &g.context);
                }
            }
            WindowEvent::MouseInput { .. } | WindowEvent::MouseWheel { .. } if self.role == Role::Follow => {}
            WindowEvent::MouseInput { state, button, .. } => {
                self.dragging = (state == ElementState::Pressed).then_some(button);
            }
            WindowEvent::CursorMoved { position, .. } => {
                let (dx, dy) = ((position.x - self.cursor.0) as f32, (position.y - self.cursor.1) as f32);
                self.cursor = (position.x, position.y);
                let cam = &mut self.camera;
                match self.dragging {
                    Some(MouseButton::Left) => {
                        cam.yaw += dx * 0.4;
                        cam.pitch = (cam.pitch + dy * 0.4).clamp(-89.0, 89.0);
                    }
                    Some(MouseButton::Right) | Some(MouseButton::Middle) => {
                        let s = cam.dist * 0.0015;
                        cam.pan = [cam.pan[0] + dx * s, cam.pan[1] - dy * s];
                    }
                    _ => {}
                }
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                self.camera.dist = (self.camera.dist * 0.9f32.powf(steps)).clamp(1.05, 30.0);
            }
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                let k = match &event.logical_key {
                    Key::Named(NamedKey::ArrowUp) => "up".to_string(),
                    Key::Named(NamedKey::ArrowDown) => "down".to_string(),
                    Key::Named(NamedKey::Escape) => "escape".to_string(),
                    Key::Character(s) => s.to_lowercase(),
                    _ => String::new(),
                };
                self.key(&k, el);
            }
            WindowEvent::RedrawRequested => {
                let started = Instant::now();
                if let Some(f) = self.camera_file.as_mut() {
                    match self.role {
                        Role::Lead => f.write(self.camera, self.light),
                        Role::Follow => {
                            if let Some((cam, light)) = f.read() {
                                self.camera = cam;
                                self.light = light;
                            }
                        }
                        Role::Solo => {}
                    }
                }
                self.draw();
                self.frames += 1;
                let now = Instant::now();
                if let Some(prev) = self.last_frame.replace(now) {
                    self.times.push(now - prev);
                    self.total = (self.total.0 + (now - prev), self.total.1 + 1);
                }
                self.update_title();
                let due: Vec<String> = self
                    .args
                    .keys
                    .iter()
                    .flat_map(|k| k.0.iter())
                    .filter(|(f, _)| *f == self.frames)
                    .map(|(_, k)| k.clone())
                    .collect();
                for k in due {
                    self.key(&k, el);
                }
                if self.args.frames.is_some_and(|n| self.frames >= n) {
                    el.exit();
                }
                if let Some(ms) = self.args.frame_ms {
                    std::thread::sleep(Duration::from_millis(ms).saturating_sub(started.elapsed()));
                }
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _el: &ActiveEventLoop) {
        if let Some(g) = &self.gfx {
            g.window.request_redraw();
        }
    }
}

/// The split view's plumbing, from the parent `celgl view --split`: the role, the camera file
/// and the window's position (CELGL_VIEW_ROLE, CELGL_VIEW_CAMERA, CELGL_VIEW_AT "X,Y").
fn split_env() -> (Role, Option<CameraFile>, Option<(i32, i32)>) {
    let role = match std::env::var("CELGL_VIEW_ROLE").as_deref() {
        Ok("lead") => Role::Lead,
        Ok("follow") => Role::Follow,
        _ => Role::Solo,
    };
    let file = std::env::var_os("CELGL_VIEW_CAMERA").filter(|_| role != Role::Solo).map(|p| CameraFile {
        path: PathBuf::from(p),
        stamp: None,
        written: None,
    });
    let at = std::env::var("CELGL_VIEW_AT").ok().and_then(|v| {
        let (x, y) = v.split_once(',')?;
        Some((x.trim().parse().ok()?, y.trim().parse().ok()?))
    });
    (role, file, at)
}

pub fn run(args: ViewArgs, model: Model, settings: Option<PathBuf>) -> Result<ExitCode, String> {
    let live = Live::read(settings);
    eprintln!(
        "celgl view: keys: {}, l light, r reset view, q quit; mouse: left drag orbits, right drag pans, wheel zooms",
        live.legend()
    );
    if std::env::var_os("DISPLAY").is_none_or(|d| d.is_empty()) {
        return Err("cannot open a window: DISPLAY is not set (celgl view needs an X display)".into());
    }
    let (role, camera_file, position) = split_env();
    let el = EventLoop::new().map_err(|e| format!("cannot open a window on {:?}: {e}", std::env::var("DISPLAY")))?;
    el.set_control_flow(ControlFlow::Poll);
    let mut app = App {
        args,
        model: Some(model),
        gfx: None,
        error: None,
        live,
        camera: Camera::default(),
        light: 0,
        size: (1, 1),
        cursor: (0.0, 0.0),
        dragging: None,
        frames: 0,
        times: Vec::new(),
        title_at: Instant::now(),
        last_frame: None,
        total: (Duration::ZERO, 0),
        role,
        camera_file,
        position,
    };
    el.run_app(&mut app).map_err(|e| format!("the window's event loop failed: {e}"))?;
    if let Some(e) = app.error {
        return Err(e);
    }
    // The context and window go before the event loop's display connection.
    drop(app.gfx.take());
    if app.total.1 > 0 {
        eprintln!(
            "celgl view: {} frames, {:.3} ms a frame (mean from frame to frame, after the first)",
            app.frames,
            app.total.0.as_secs_f64() * 1e3 / app.total.1 as f64
        );
    }
    Ok(ExitCode::SUCCESS)
}
