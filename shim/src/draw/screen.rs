//! Screen outlines (`outline-method=screen`): at the program's swap (GLX, EGL; at glFinish
//! too under `outline-finish=on`, for OSMesa programs, which never swap) the depth buffer is
//! copied into a depth texture of celgl's own (glCopyTexSubImage2D) and a quad over the
//! viewport runs the edge program ([`fragment_source`]): a pixel is inked when a pixel of lit
//! geometry within `outline` pixels of it is nearer than it by more than a surface facing the
//! viewer within [`MAX_TILT_DEG`] degrees can be (a depth discontinuity: a silhouette or an
//! object in front of another), so the ink lies on the far side of the edge, outside the near
//! object, as wide as the setting in screen pixels at any distance.
//!
//! Lit geometry: the depth written while lighting is on. When the program switches lighting
//! off after lit filled polygons (to draw text, a HUD, wireframes), the depth buffer is copied
//! into a second texture first; at the swap a pixel counts as lit where the depth now equals
//! that copy (nothing unlit was drawn over it since). The limits: an unlit draw made before the
//! last lit one of the frame and still visible counts as lit; lit lines and points drawn with
//! lighting on count as lit; a lighting switch inside a display list is not seen (the copy is
//! taken at the next one outside a list, or at the swap).

use super::Draw;
use crate::real::call;
use celgl::gl as e;
use celgl::settings::OutlineMethod;
use celgl::state::GlState;
use glam::Mat4;

/// A surface tilted more than this from facing the viewer counts as an edge: its depth changes
/// by more than tan(85 deg) = 11.43 pixel footprints per pixel. A smooth silhouette's own
/// last fraction of a pixel inside (where the surface turns further away) can be inked too;
/// a flat floor seen at a grazing angle beyond this is.
pub const MAX_TILT_DEG: f64 = 85.0;

/// `outline-color-edges`: neighbours whose colours differ by more than this in some channel
/// (32 of 255 levels) are on two sides of a colour edge; smaller steps (dithering, texture
/// detail, fog) are not.
pub const COLOUR_STEP: f32 = 0.125;

/// The screen outline state of a context.
#[derive(Default)]
pub struct ScreenInk {
    /// The edge programs for (width, colour), with the lit depth and with all of it lit, each
    /// with and without colour edges (indexed by `all_lit + 2 colour`), built on first use:
    /// None inside when it failed.
    program: [Option<(ProgramKey, Option<Program>)>; 4],
    /// Lit filled polygons were drawn since the last copy of the lit depth.
    lit_since: bool,
    /// The lit depth was copied this frame, over this viewport (texture 1 holds it).
    snapped: Option<[i32; 4]>,
    /// The projection of the last lit draw (linearises the depth).
    proj: Option<Mat4>,
    /// The depth buffer's bits (None: not asked yet).
    depth_bits: Option<i32>,
}

/// What the edge program is built for: the width and the colour.
type ProgramKey = (u32, [u8; 3]);

#[derive(Clone, Copy)]
struct Program {
    id: u32,
    texel: i32,
    origin: i32,
    lin: i32,
    wc: i32,
    slope: i32,
    quantum: i32,
}

/// The vertex shader: the quad's corners are given in clip coordinates.
const VERTEX: &str = "#version 120\nvoid main() {\n    gl_Position = gl_Vertex;\n}\n";

/// The edge program's fragment shader for an outline `n` pixels wide in colour `rgb`. The
/// depth w in [0, 1] is linearised with the projection P (column-major) to the eye distance
/// d = (P32 - z P33) / (P22 - z P23), z = 2w - 1 (exact for glOrtho and glFrustum alike,
/// depth range [0, 1]), written (A + B w) / (C + D w) with `u_lin` = (P32 + P33, -2 P33,
/// P22 + P23, -2 P23). A pixel of the surface at distance d covers 2 w_c / (|P11| H) eye units
/// (w_c = P33 - P23 d, `u_wc` = (P33, -P23), H the viewport height), so a surface tilted by at
/// most [`MAX_TILT_DEG`] changes d by at most k w_c `u_slope` over k pixels, `u_slope` =
/// 2 tan(MAX_TILT_DEG) / (|P11| H). Two depth quanta at x (`u_quantum`; at least those at the
/// nearer q) are taken off x's distance so the depth buffer's rounding never makes an edge.
/// The offsets within `n` are unrolled. `all_lit`: the whole depth buffer is lit geometry's
/// (no `u_lit` to compare with).
///
/// `colour` (`outline-color-edges=on`): a pixel x of lit geometry is also inked when a lit q
/// within `n` lies on the same surface as far as depth can tell (no depth jump between them
/// either way: |d_q - d_x| within x's own bound) and its colour in the frame (`u_color`, a copy
/// of the colour buffer) differs from x's by more than [`COLOUR_STEP`] in some channel while
/// being brighter (Rec. 601 luma, by more than 1/500): a line `n` wide on the darker side of
/// every colour edge, band edges and creases between differently lit faces included.
pub fn fragment_source(n: u32, rgb: [u8; 3], all_lit: bool, colour: bool) -> String {
    let c = rgb.map(|x| x as f32 / 255.0);
    let n = n.max(1) as i32;
    let mut taps = String::new();
    for j in -n..=n {
        for i in -n..=n {
            let r2 = i * i + j * j;
            if r2 == 0 || r2 > n * n {
                continue;
            }
            let k = (r2 as f64).sqrt();
            let lit = if all_lit { String::new() } else { " * float(dq == texture2D(u_lit, q).r)".to_string() };
            taps.push_str(&format!(
                "    q = c + vec2({:.1}, {:.1}) * u_texel;\n    dq = texture2D(u_depth, q).r;\n    eq = eye(dq);\n    \
                 ink = max(ink, step(eq + {k:?} * u_slope * abs(u_wc.x + u_wc.y * eq), lim){lit});\n",
                i as f64, j as f64
            ));
            if colour {
                taps.push_str(&format!(
                    "    cq = texture2D(u_color, q).rgb;\n    dc = abs(cq - cx);\n    \
                     ink = max(ink, litx * float(dq < 1.0){lit} * step(abs(eq - ex), {k:?} * u_slope * abs(u_wc.x + u_wc.y * ex) + (ex - lim)) \
                     * step({COLOUR_STEP:?}, max(max(dc.r, dc.g), dc.b)) * step(lx + 0.002, dot(cq, LUMA)));\n"
                ));
            }
        }
    }
    let lit_x = if all_lit { String::new() } else { " * float(wx == texture2D(u_lit, c).r)".to_string() };
    let colour_decl =
        if colour { "uniform sampler2D u_color;\nconst vec3 LUMA = vec3(0.299, 0.587, 0.114);\n" } else { "" };
    let colour_x = if colour {
        format!(
            "    vec3 cx = texture2D(u_color, c).rgb;\n    float lx = dot(cx, LUMA);\n    float litx = float(wx < 1.0){lit_x};\n    vec3 cq, dc;\n"
        )
    } else {
        String::new()
    };
    format!(
        "#version 120
{colour_decl}uniform sampler2D u_depth;
uniform sampler2D u_lit;
uniform vec2 u_texel;
uniform vec2 u_origin;
uniform vec4 u_lin;
uniform vec2 u_wc;
uniform float u_slope;
uniform float u_quantum;
float eye(float w) {{
    return (u_lin.x + u_lin.y * w) / (u_lin.z + u_lin.w * w);
}}
void main() {{
    vec2 c = (gl_FragCoord.xy - u_origin) * u_texel;
    float wx = texture2D(u_depth, c).r;
    float ex = eye(wx);
    float lim = ex - abs(eye(min(wx + u_quantum, 1.0)) - ex);
    float ink = 0.0;
    vec2 q;
    float dq, eq;
{colour_x}{taps}    if (ink == 0.0) discard;
    gl_FragColor = vec4({:?}, {:?}, {:?}, 1.0);
}}
",
        c[0], c[1], c[2]
    )
}

/// At a GLX or EGL swap, before the real one: the current context's screen outlines.
pub fn at_swap() {
    frame_end(false);
}

/// At glFinish: the same under `outline-finish=on`.
pub fn at_finish() {
    frame_end(true);
}

fn frame_end(finish: bool) {
    crate::context::with_current(|c| {
        // Never while a list compiles: the GL calls would be compiled into it.
        if c.state.list_mode.is_none() {
            c.draw.screen_at_frame_end(finish);
        }
    });
}

fn get_i(p: u32) -> i32 {
    let mut v = 0i32;
    call!(glGetIntegerv(p, &mut v));
    v
}

fn viewport() -> [i32; 4] {
    let mut vp = [0i32; 4];
    call!(glGetIntegerv(e::VIEWPORT, vp.as_mut_ptr()));
    vp
}

/// Whether one more glPushAttrib fits on the attribute stack.
fn attrib_room() -> bool {
    get_i(e::ATTRIB_STACK_DEPTH) < get_i(e::prefixed::GL_MAX_ATTRIB_STACK_DEPTH)
}

impl Draw {
    /// Whether screen outlines are on.
    #[inline]
    fn screen_on(&self) -> bool {
        self.outline.0 > 0
            && self.outline.2 == OutlineMethod::Screen
            && self.settings.mode != celgl::settings::Mode::Off
    }

    /// A lit draw with state `st`: noted for the swap when it is filled polygons under the
    /// depth test (`celgl::plan::screen_ink_applies`).
    #[inline]
    pub(super) fn screen_note(&mut self, st: &GlState, kind: celgl::plan::DrawKind) {
        if self.screen_on() && celgl::plan::screen_ink_applies(st, kind) {
            self.screen.lit_since = true;
            self.screen.proj = Some(st.projection.top());
        }
    }

    /// What screen outlines need of the driver: GLSL, a depth buffer and room on the
    /// attribute stack; said once where one is missing.
    fn screen_ready(&mut self) -> bool {
        if !self.gpu().is_some_and(|g| g.glsl) {
            self.say_once("outline-method=screen: the driver has no GLSL 1.20, no outlines drawn");
            return false;
        }
        let bits = *self.screen.depth_bits.get_or_insert_with(|| get_i(e::DEPTH_BITS));
        if bits <= 0 {
            self.say_once("outline-method=screen: the drawable has no depth buffer, no outlines drawn");
            return false;
        }
        if !attrib_room() {
            self.say_once("outline-method=screen: the program's attribute stack is full, no outlines drawn there");
            return false;
        }
        true
    }

    /// Lighting went off (the program is about to draw unlit things): the depth of the lit
    /// geometry drawn since the last copy is copied into texture 1.
    pub fn screen_lighting_off(&mut self) {
        if !self.screen_on() || !self.screen.lit_since || self.active.is_some() || self.inside.is_inside() {
            return;
        }
        self.screen.lit_since = false;
        if !self.screen_ready() {
            return;
        }
        let vp = viewport();
        if vp[2] <= 0 || vp[3] <= 0 {
            return;
        }
        call!(glPushAttrib(e::TEXTURE_BIT | e::PIXEL_MODE_BIT));
        let ok = self.copy_depth(1, vp);
        call!(glPopAttrib());
        self.screen.snapped = ok.then_some(vp);
    }

    /// The end of a frame (a swap, or glFinish under `outline-finish=on`): the outlines drawn
    /// into the frame, every state they touch put back; the frame's notes cleared.
    pub fn screen_at_frame_end(&mut self, finish: bool) {
        let lit = std::mem::take(&mut self.screen.lit_since);
        let snapped = self.screen.snapped.take();
        if !self.screen_on() || (finish && !crate::config::settings().outline_finish) {
            return;
        }
        if (!lit && snapped.is_none()) || self.active.is_some() || self.inside.is_inside() {
            return;
        }
        let Some(proj) = self.screen.proj else { return };
        if !self.screen_ready() {
            return;
        }
        let vp = viewport();
        // The lit depth: the copy taken when lighting went off, if no lit drawing came after
        // it; else everything in the depth buffer is lit.
        let all_lit = lit || snapped != Some(vp);
        let colour = crate::config::settings().outline_color_edges && self.screen_colour_ready();
        let Some(prog) = self.screen_program(all_lit, colour) else { return };
        if vp[2] <= 0 || vp[3] <= 0 {
            return;
        }
        let p11 = proj.col(1).y.abs();
        if !(p11 > 0.0 && p11.is_finite()) {
            return;
        }
        let mut program = 0i32;
        call!(glGetIntegerv(e::CURRENT_PROGRAM, &mut program));
        call!(glPushAttrib(e::ALL_ATTRIB_BITS));
        if self.copy_depth(0, vp) {
            let tex = self.gpu.as_ref().map_or([0; 2], |g| [g.screen_tex[0].0, g.screen_tex[1].0]);
            if !all_lit {
                call!(glActiveTexture(e::TEXTURE1));
                call!(glBindTexture(e::TEXTURE_2D, tex[1]));
                call!(glActiveTexture(e::TEXTURE0));
            }
            call!(glBindTexture(e::TEXTURE_2D, tex[0]));
            if !colour || self.copy_colour(vp) {
                draw_quad(&prog, proj, vp, self.screen.depth_bits.unwrap_or(24));
            }
        }
        call!(glUseProgram(program as u32));
        call!(glPopAttrib());
    }

    /// Colour edges need a third texture unit for the fragment shader (GL 2.0 promises two);
    /// said once where it is missing.
    fn screen_colour_ready(&mut self) -> bool {
        if get_i(e::MAX_TEXTURE_IMAGE_UNITS) >= 3 {
            return true;
        }
        self.say_once("outline-color-edges: the driver has fewer than 3 texture image units, depth edges only");
        false
    }

    /// Copies the colour buffer the frame was drawn into (the draw buffer, read through
    /// glReadBuffer inside the caller's glPushAttrib) over `vp` into screen texture 2, bound on
    /// unit 2; unit 0 active again after. False where no texture could be made.
    fn copy_colour(&mut self, vp: [i32; 4]) -> bool {
        let draw_buffer = get_i(e::DRAW_BUFFER);
        if draw_buffer != 0 {
            call!(glReadBuffer(draw_buffer as u32));
        }
        call!(glActiveTexture(e::TEXTURE2));
        let ok = self.copy_to(2, vp, e::RGBA8);
        call!(glActiveTexture(e::TEXTURE0));
        ok
    }

    /// The edge program of the current width and colour, built on first use.
    fn screen_program(&mut self, all_lit: bool, colour: bool) -> Option<Program> {
        let key = (self.outline.0, self.outline.1);
        let slot = all_lit as usize + 2 * colour as usize;
        if let Some((k, p)) = self.screen.program[slot] {
            if k == key {
                return p;
            }
            if let Some(p) = p {
                call!(glDeleteProgram(p.id));
            }
        }
        let g = self.gpu.as_ref()?;
        let fs = fragment_source(key.0, key.1, all_lit, colour);
        let p = match crate::shader::build_from(g.glow(), VERTEX, &fs) {
            Ok(p) => {
                let id = p.0.get();
                let loc = |name: &std::ffi::CStr| {
                    let mut l = -1;
                    if let Some(f) = crate::real::gl().glGetUniformLocation {
                        // SAFETY: a linked program of this context and a NUL-terminated name.
                        l = unsafe { f(id, name.as_ptr()) };
                    }
                    l
                };
                let prog = Program {
                    id,
                    texel: loc(c"u_texel"),
                    origin: loc(c"u_origin"),
                    lin: loc(c"u_lin"),
                    wc: loc(c"u_wc"),
                    slope: loc(c"u_slope"),
                    quantum: loc(c"u_quantum"),
                };
                let mut current = 0i32;
                call!(glGetIntegerv(e::CURRENT_PROGRAM, &mut current));
                call!(glUseProgram(id));
                call!(glUniform1i(loc(c"u_depth"), 0));
                call!(glUniform1i(loc(c"u_lit"), 1));
                if colour {
                    call!(glUniform1i(loc(c"u_color"), 2));
                }
                call!(glUseProgram(current as u32));
                Some(prog)
            }
            Err(log) => {
                crate::config::log(&format!("cannot build the screen outline program: {}", log.trim()));
                None
            }
        };
        self.screen.program[slot] = Some((key, p));
        p
    }

    /// Copies the depth buffer over `vp` into screen texture `i` (made or resized first),
    /// bound on the active unit, depth scale and bias at identity. The caller has pushed the
    /// texture and pixel-mode attributes. False where no texture could be made.
    fn copy_depth(&mut self, i: usize, vp: [i32; 4]) -> bool {
        call!(glActiveTexture(e::TEXTURE0));
        call!(glPixelTransferf(e::DEPTH_SCALE, 1.0));
        call!(glPixelTransferf(e::DEPTH_BIAS, 0.0));
        self.copy_to(i, vp, e::DEPTH_COMPONENT)
    }

    /// Copies the buffer of `format` (GL_DEPTH_COMPONENT or GL_RGBA8) over `vp` into screen
    /// texture `i` (made or resized first), bound on the active unit.
    fn copy_to(&mut self, i: usize, vp: [i32; 4], format: u32) -> bool {
        let Some(g) = self.gpu.as_mut() else { return false };
        let (w, h) = (vp[2], vp[3]);
        let (mut name, size) = g.screen_tex[i];
        if name == 0 {
            name = match g.new_texture_name() {
                Some(n) => n,
                None => return false,
            };
            call!(glBindTexture(e::TEXTURE_2D, name));
            for (p, v) in [
                (e::TEXTURE_MIN_FILTER, e::NEAREST),
                (e::TEXTURE_MAG_FILTER, e::NEAREST),
                (e::TEXTURE_WRAP_S, e::CLAMP_TO_EDGE),
                (e::TEXTURE_WRAP_T, e::CLAMP_TO_EDGE),
                (e::TEXTURE_COMPARE_MODE, e::NONE),
            ] {
                call!(glTexParameteri(e::TEXTURE_2D, p, v as i32));
            }
        } else {
            call!(glBindTexture(e::TEXTURE_2D, name));
        }
        if size == (w, h) {
            call!(glCopyTexSubImage2D(e::TEXTURE_2D, 0, 0, 0, vp[0], vp[1], w, h));
        } else {
            call!(glCopyTexImage2D(e::TEXTURE_2D, 0, format, vp[0], vp[1], w, h, 0));
        }
        g.screen_tex[i] = (name, (w, h));
        true
    }
}

/// The edge program over the viewport, in a state where only it decides what is written.
/// The caller has pushed every attribute and put the current program back.
fn draw_quad(p: &Program, proj: Mat4, vp: [i32; 4], depth_bits: i32) {
    for cap in [
        e::DEPTH_TEST,
        e::STENCIL_TEST,
        e::ALPHA_TEST,
        e::BLEND,
        e::SCISSOR_TEST,
        e::CULL_FACE,
        e::POLYGON_STIPPLE,
        e::COLOR_LOGIC_OP,
        e::POLYGON_SMOOTH,
    ] {
        call!(glDisable(cap));
    }
    let planes = get_i(e::prefixed::GL_MAX_CLIP_PLANES).clamp(0, 32) as u32;
    for i in 0..planes {
        call!(glDisable(e::CLIP_PLANE0 + i));
    }
    call!(glPolygonMode(e::FRONT_AND_BACK, e::FILL));
    call!(glColorMask(1, 1, 1, 1));
    call!(glUseProgram(p.id));
    let (c2, c3) = (proj.col(2), proj.col(3));
    call!(glUniform2f(p.texel, 1.0 / vp[2] as f32, 1.0 / vp[3] as f32));
    call!(glUniform2f(p.origin, vp[0] as f32, vp[1] as f32));
    let (p22, p32, p23, p33) = (c2.z, c3.z, c2.w, c3.w);
    call!(glUniform4f(p.lin, p32 + p33, -2.0 * p33, p22 + p23, -2.0 * p23));
    call!(glUniform2f(p.wc, p33, -p23));
    let slope = 2.0 * MAX_TILT_DEG.to_radians().tan() / (proj.col(1).y.abs() as f64 * vp[3] as f64);
    call!(glUniform1f(p.slope, slope as f32));
    call!(glUniform1f(p.quantum, 2.0 / (1u64 << depth_bits.clamp(8, 32)) as f32));
    call!(glBegin(e::QUADS));
    for (x, y) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        call!(glVertex2f(x, y));
    }
    call!(glEnd());
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_edge_shader_bakes_width_and_colour() {
        let s = fragment_source(3, [255, 0, 0], true, false);
        // The offsets within 3 pixels: 28 of them, (3, 0) and (2, 2) (length sqrt 8) in,
        // (3, 1) (sqrt 10) out; no lit comparison when all is lit.
        assert_eq!(s.matches("texture2D(u_depth, q)").count(), 28, "{s}");
        assert!(s.contains("vec2(3.0, 0.0)") && s.contains("vec2(2.0, 2.0)") && !s.contains("vec2(3.0, 1.0)"));
        assert!(s.contains("2.8284271247461903 * u_slope") && !s.contains("== texture2D(u_lit"), "{s}");
        assert!(s.contains("vec4(1.0, 0.0, 0.0, 1.0)"), "{s}");
        let s = fragment_source(2, [0, 0, 0], false, false);
        assert_eq!(s.matches("dq == texture2D(u_lit, q).r").count(), 12, "{s}");
        assert!(!s.contains("u_color"), "no colour edges unless asked: {s}");
        // Colour edges: one colour fetch per offset (plus x's), the step and the luma test.
        let s = fragment_source(2, [0, 0, 0], false, true);
        assert_eq!(s.matches("texture2D(u_color, ").count(), 13, "{s}");
        assert!(s.contains("step(0.125, max(max(dc.r, dc.g), dc.b))") && s.contains("step(lx + 0.002, dot(cq, LUMA))"));
        assert!((MAX_TILT_DEG.to_radians().tan() - 11.430052).abs() < 1e-5);
    }
}
