//! The shim's own GL objects, made with glow through the real driver: the ramp textures and
//! the toon programs. The ramp they realise is the context's (`Draw`), handed in.

use crate::real::{call, gl, resolve};
use crate::shader::{RampGlsl, ToonPrograms, Variant};
use celgl::gl as e;
use celgl::ramp::{to_u8, Ramp};
use glam::Vec3;
use glow::HasContext;
use std::collections::{HashMap, HashSet};

/// At most this many cached colour ramps per context; past it the cache starts over, so a
/// program animating its material colours cannot grow memory without bound.
const MAX_RAMPS: usize = 4096;

/// Texels a side of the rim cube map's faces (`Gpu::rim_cube`).
const RIM_CUBE: usize = 256;

/// An ink program and the location of its one uniform.
type InkProgram = (u32, i32);

/// What the toon program's sources take from the ramp and the driver (`flat_varyings`: it
/// compiles GLSL 1.30).
fn ramp_glsl(ramp: &Ramp, flat_varyings: bool) -> RampGlsl {
    RampGlsl { flat_varyings, ..RampGlsl::of(ramp) }
}

/// A context's ramp textures and what it learned about the driver.
pub struct Gpu {
    glow: glow::Context,
    /// GL_MAX_TEXTURE_UNITS: the ramp goes on the last one.
    pub max_units: u32,
    /// The driver offers GLSL 1.20 (GL 2.0 or later, not ES).
    pub glsl: bool,
    /// And GLSL 1.30 (GL 3.0 or later): `RampGlsl::flat_varyings`.
    glsl130: bool,
    color_ramps: HashMap<[u8; 6], u32>,
    /// The CPU ramp's specular textures (`Gpu::specular_ramp`), by their highlight colour.
    spec_ramps: HashMap<[u8; 3], u32>,
    /// The CPU ramp's rim cube maps (`Gpu::rim_cube`), by the rim's width (bits) and colour.
    rim_cubes: HashMap<u32, u32>,
    weight_ramp: Option<u32>,
    /// Texture names the program has bound or deleted itself (GL 1.1 lets it pick names
    /// without glGenTextures): celgl never takes one of these for a ramp.
    program_names: HashSet<u32>,
    has_unpack_buffer: bool,
    /// The driver keeps buffer objects in the host's memory (Mesa's software rasterizers:
    /// llvmpipe, softpipe, swrast) and can copy one out (glGetBufferSubData): a buffer's
    /// normals are then read at an array draw to vouch for the lean program, a copy where
    /// the robust vertex shader costs the CPU some 20 instructions a vertex. On a GPU the copy
    /// would wait for the GPU and the robust selects cost next to nothing: not read.
    pub host_buffers: bool,
    /// The driver has immutable buffer storage, whose flags may refuse a read mapping.
    pub buffer_storage: bool,
    /// The toon program: built on first use; Err once it failed (logged).
    programs: Option<ToonPrograms>,
    /// Toon programs bound afresh (each costs the driver about as much as a small draw):
    /// `program_binds:` in the report.
    pub binds: u64,
    /// The ink program (`celgl::ink`) and its colour: None until first asked for, then the
    /// program, or None when it failed (logged once per colour).
    ink: Option<([u8; 3], Option<InkProgram>)>,
    /// The hull ink program, as `ink`, with its offset uniform's location.
    ink_hull: Option<([u8; 3], Option<InkProgram>)>,
    /// The textures of screen outlines (`crate::draw::screen`: the depth, the lit depth, the
    /// colour for `outline-color-edges`): name (0: none yet) and the size it was allocated at.
    pub screen_tex: [(u32, (i32, i32)); 3],
    /// Texture queries by name (GL 4.5 or ARB_direct_state_access), where the driver has them.
    pub texture_queries: Option<TextureQueries>,
}

/// glGetTextureParameteriv and glGetTextureLevelParameteriv: a texture's parameters asked
/// by its name, without binding it (the program's binding and error state stay as they are).
#[derive(Clone, Copy)]
pub struct TextureQueries {
    pub parameter: unsafe extern "C" fn(u32, u32, *mut i32),
    pub level_parameter: unsafe extern "C" fn(u32, i32, u32, *mut i32),
}

impl TextureQueries {
    /// The functions, where the context offers them (GetProcAddress alone says nothing:
    /// Mesa hands out every name).
    fn of(glow: &glow::Context) -> Option<TextureQueries> {
        let v = glow.version();
        let offered = ((v.major, v.minor) >= (4, 5) && !v.is_embedded)
            || glow.supported_extensions().contains("GL_ARB_direct_state_access");
        if !offered {
            return None;
        }
        let p = resolve(c"glGetTextureParameteriv");
        let l = resolve(c"glGetTextureLevelParameteriv");
        if p.is_null() || l.is_null() {
            return None;
        }
        // SAFETY: non-null addresses the driver gave for these names, whose GL signatures
        // these are (GL 4.5 section 8.11).
        unsafe {
            Some(TextureQueries {
                parameter: std::mem::transmute::<*const std::ffi::c_void, unsafe extern "C" fn(u32, u32, *mut i32)>(p),
                level_parameter: std::mem::transmute::<
                    *const std::ffi::c_void,
                    unsafe extern "C" fn(u32, i32, u32, *mut i32),
                >(l),
            })
        }
    }
}

impl Gpu {
    /// Prepares the shim's GL side for the current context. None when the driver lacks
    /// multitexture or 1D textures (then lit drawing that needs them passes through).
    pub fn new() -> Option<Gpu> {
        gl().glTexImage1D?;
        gl().glMultiTexCoord1f?;
        gl().glActiveTexture?;
        // SAFETY: the loader returns the real driver's functions (or null); a context is
        // current (we are inside the program's GL call on this thread).
        let glow = unsafe { glow::Context::from_loader_function_cstr(resolve) };
        let mut units = 0i32;
        call!(glGetIntegerv(e::prefixed::GL_MAX_TEXTURE_UNITS, &mut units));
        let v = glow.version();
        let has_unpack_buffer = (v.major, v.minor) >= (2, 1);
        let glsl = (v.major, v.minor) >= (2, 0) && !v.is_embedded;
        let glsl130 = glsl && v.major >= 3;
        // SAFETY: a plain query on the current context.
        let renderer = unsafe { glow::HasContext::get_parameter_string(&glow, glow::RENDERER) };
        let software = ["llvmpipe", "softpipe", "swrast"].iter().any(|r| renderer.contains(r));
        let host_buffers = software && gl().glGetBufferSubData.is_some() && gl().glBindBuffer.is_some();
        // Immutable buffer storage (GL 4.4, ARB_buffer_storage) may refuse a read mapping.
        let storage = (v.major, v.minor) >= (4, 4) || glow.supported_extensions().contains("GL_ARB_buffer_storage");
        Some(Gpu {
            host_buffers,
            buffer_storage: storage,
            max_units: units.clamp(0, 32) as u32,
            glsl,
            glsl130,
            color_ramps: HashMap::new(),
            spec_ramps: HashMap::new(),
            rim_cubes: HashMap::new(),
            weight_ramp: None,
            binds: 0,
            program_names: HashSet::new(),
            has_unpack_buffer,
            programs: None,
            ink: None,
            ink_hull: None,
            texture_queries: TextureQueries::of(&glow),
            screen_tex: [(0, (0, 0)); 3],
            glow,
        })
    }

    /// Binds the toon program variant for a draw, with `ramp` on `unit`; false when it
    /// cannot be built (or the driver has no GLSL).
    /// `model`: the uniforms of a `Variant::model_uniforms` variant, set from the model.
    pub fn bind_program(
        &mut self,
        ramp: &Ramp,
        unit: u32,
        v: &Variant,
        model: Option<&celgl::toon::ModelUniforms>,
    ) -> bool {
        if !self.glsl {
            return false;
        }
        let glow = &self.glow;
        let flat = self.glsl130;
        let progs = self.programs.get_or_insert_with(|| ToonPrograms::new(unit, ramp_glsl(ramp, flat)));
        let bound = progs.bind(glow, v, model);
        self.binds += u64::from(bound);
        bound
    }

    /// Sets the model uniforms of the bound program of `v` (a kept binding's next draw) where
    /// they differ from `u`.
    pub fn set_model_uniforms(&mut self, v: &Variant, u: &celgl::toon::ModelUniforms) {
        if let Some(progs) = self.programs.as_mut() {
            progs.set_model(&self.glow, v, u);
        }
    }

    /// The name of the toon program variant for a draw with `ramp` on `unit`, built on first
    /// use but not bound (building binds and unbinds it), with the cache's drain count after:
    /// names taken under one count are all alive. None where it cannot be built.
    pub fn program_name(&mut self, ramp: &Ramp, unit: u32, v: &Variant) -> Option<(u32, u32)> {
        if !self.glsl {
            return None;
        }
        let glow = &self.glow;
        let flat = self.glsl130;
        let progs = self.programs.get_or_insert_with(|| ToonPrograms::new(unit, ramp_glsl(ramp, flat)));
        let p = progs.program(glow, v)?;
        Some((p.0.get(), progs.drains()))
    }

    /// The ink program of colour `rgb` (`hull`: the hull variant) and the location of its
    /// uniform (the hull's `u_offset`, the lines' `u_facing`: `crate::shader::ink_sources`),
    /// built on first use; None where the driver has no GLSL or the program failed (logged once).
    pub fn ink_program(&mut self, rgb: [u8; 3], hull: bool) -> Option<InkProgram> {
        if !self.glsl {
            return None;
        }
        let slot = if hull { &mut self.ink_hull } else { &mut self.ink };
        match *slot {
            Some((c, p)) if c == rgb => return p,
            Some((_, Some((old, _)))) => call!(glDeleteProgram(old)), // the colour changed (a reload)
            _ => {}
        }
        let p = match crate::shader::build_ink(&self.glow, rgb, hull) {
            Ok(p) => {
                let name = if hull { "u_offset" } else { "u_facing" };
                // SAFETY: a query of a linked program of this context.
                let loc = unsafe { self.glow.get_uniform_location(p, name) }.map_or(-1, |l| l.0 as i32);
                Some((p.0.get(), loc))
            }
            Err(log) => {
                crate::config::log(&format!("cannot build the ink program: {}", log.trim()));
                None
            }
        };
        *(if hull { &mut self.ink_hull } else { &mut self.ink }) = Some((rgb, p));
        p
    }

    /// The ramp texture of a material's shadow and lit colours, made and uploaded the first
    /// time these colours are seen. Leaves it bound on the active unit when it was made.
    pub fn color_ramp(&mut self, ramp: &Ramp, shadow: Vec3, lit: Vec3) -> u32 {
        let key = [to_u8(shadow.x), to_u8(shadow.y), to_u8(shadow.z), to_u8(lit.x), to_u8(lit.y), to_u8(lit.z)];
        if let Some(&t) = self.color_ramps.get(&key) {
            return t;
        }
        if self.color_ramps.len() >= MAX_RAMPS {
            for (_, t) in self.color_ramps.drain() {
                call!(glDeleteTextures(1, &t));
            }
        }
        let texels = ramp.color_texels(shadow, lit);
        let t = self.upload(&texels, ramp.border() > 0.0);
        self.color_ramps.insert(key, t);
        t
    }

    /// The CPU ramp's second ramp, over GL's specular term (the seed's viewer-dependent
    /// highlights by multitexturing): two texels, none below the threshold and the highlight
    /// colour `c` above, added to the bands (GL_ADD; alpha 1, which GL_ADD multiplies the
    /// fragment's alpha by). Made the first time `c` is seen; leaves it
    /// bound on the active unit when it was made.
    pub fn specular_ramp(&mut self, c: Vec3) -> u32 {
        let key = [to_u8(c.x), to_u8(c.y), to_u8(c.z)];
        if let Some(&t) = self.spec_ramps.get(&key) {
            return t;
        }
        if self.spec_ramps.len() >= MAX_RAMPS {
            for (_, t) in self.spec_ramps.drain() {
                call!(glDeleteTextures(1, &t));
            }
        }
        let t = self.upload(&[[0, 0, 0, 255], [key[0], key[1], key[2], 255]], false);
        self.spec_ramps.insert(key, t);
        t
    }

    /// The rim light's cube map for the CPU ramp (`rim=W` without GLSL): looked up by the
    /// eye-space normal n (GL_NORMAL_MAP coordinates), a texel's luminance is 1 where its
    /// direction d has d.z / |d| < `width` (N.V with V = (0, 0, 1), the shader's view
    /// direction under glOrtho), else 0: under GL_BLEND with the rim colour as the unit's
    /// environment colour (`scope::RimUnit`) the rim replaces the band colour there and
    /// alpha is the fragment's. One per width (the colour is not in the texture). RIM_CUBE
    /// texels a side, NEAREST: the decision is the texel centre's, within half a texel
    /// (2 / RIM_CUBE in face coordinates, so under 0.004 in N.V) of the exact one. Made on
    /// the active unit (binds its cube map target).
    pub fn rim_cube(&mut self, width: f32) -> u32 {
        let key = width.to_bits();
        if let Some(&t) = self.rim_cubes.get(&key) {
            return t;
        }
        if self.rim_cubes.len() >= 64 {
            for (_, t) in self.rim_cubes.drain() {
                call!(glDeleteTextures(1, &t));
            }
        }
        let n = RIM_CUBE;
        let g = &self.glow;
        // SAFETY: plain GL calls on the current context with valid enums; each face's slice
        // holds exactly n * n bytes of a LUMINANCE / UNSIGNED_BYTE image, rows of n bytes
        // (n a multiple of 4: the unpack alignment UnpackDefaults leaves is met).
        let t = unsafe {
            let Some(tex) = self.new_texture_name().and_then(std::num::NonZeroU32::new).map(glow::NativeTexture) else {
                return 0;
            };
            g.bind_texture(glow::TEXTURE_CUBE_MAP, Some(tex));
            for pname in [glow::TEXTURE_MIN_FILTER, glow::TEXTURE_MAG_FILTER] {
                g.tex_parameter_i32(glow::TEXTURE_CUBE_MAP, pname, glow::NEAREST as i32);
            }
            for pname in [glow::TEXTURE_WRAP_S, glow::TEXTURE_WRAP_T, glow::TEXTURE_WRAP_R] {
                g.tex_parameter_i32(glow::TEXTURE_CUBE_MAP, pname, glow::CLAMP_TO_EDGE as i32);
            }
            let _unpack = UnpackDefaults::set(g, self.has_unpack_buffer);
            for face in 0..6u32 {
                let mut bytes = Vec::with_capacity(n * n);
                for row in 0..n {
                    for col in 0..n {
                        // Face coordinates of the texel centre (GL 2.1 table 3.21).
                        let sc = 2.0 * (col as f32 + 0.5) / n as f32 - 1.0;
                        let tc = 2.0 * (row as f32 + 0.5) / n as f32 - 1.0;
                        let d = match face {
                            0 => [1.0, -tc, -sc],
                            1 => [-1.0, -tc, sc],
                            2 => [sc, 1.0, tc],
                            3 => [sc, -1.0, -tc],
                            4 => [sc, -tc, 1.0],
                            _ => [-sc, -tc, -1.0],
                        };
                        let nv = d[2] / (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                        bytes.push(if nv < width { 255 } else { 0 });
                    }
                }
                g.tex_image_2d(
                    glow::TEXTURE_CUBE_MAP_POSITIVE_X + face,
                    0,
                    0x8040, // GL_LUMINANCE8 (GL 1.1; glow has no name for it)
                    n as i32,
                    n as i32,
                    0,
                    glow::LUMINANCE,
                    glow::UNSIGNED_BYTE,
                    Some(&bytes),
                );
            }
            tex.0.get()
        };
        self.rim_cubes.insert(key, t);
        t
    }

    /// The ramp changed (the settings were read again): the ramp textures and the programs
    /// (which hold the ramp's coordinate map) are deleted, made again when next needed.
    pub fn ramp_changed(&mut self) {
        for (_, t) in self.color_ramps.drain() {
            call!(glDeleteTextures(1, &t));
        }
        if let Some(t) = self.weight_ramp.take() {
            call!(glDeleteTextures(1, &t));
        }
        for (_, t) in self.rim_cubes.drain() {
            call!(glDeleteTextures(1, &t));
        }
        if let Some(p) = self.programs.take() {
            p.delete(&self.glow);
        }
    }

    /// The ramp of band weights (for per-vertex colours).
    pub fn weight_ramp(&mut self, ramp: &Ramp) -> u32 {
        if let Some(t) = self.weight_ramp {
            return t;
        }
        let texels = ramp.weight_texels();
        let t = self.upload(&texels, ramp.border() > 0.0);
        self.weight_ramp = Some(t);
        t
    }

    /// The program binds or deletes texture `name`. If celgl's ramp has that name, the ramp
    /// is deleted first (and made again under another name when next needed), so the program
    /// gets what stock GL gives it: a new texture object, or the deletion of nothing.
    pub fn program_uses_texture(&mut self, name: u32) {
        if name == 0 || !self.program_names.insert(name) && !self.owns_texture(name) {
            return;
        }
        if self.weight_ramp == Some(name) {
            self.weight_ramp = None;
        } else if let Some(t) = self.screen_tex.iter_mut().find(|t| t.0 == name) {
            *t = (0, (0, 0));
        } else if let Some(key) = self.color_ramps.iter().find(|(_, &t)| t == name).map(|(k, _)| *k) {
            self.color_ramps.remove(&key);
        } else if let Some(key) = self.spec_ramps.iter().find(|(_, &t)| t == name).map(|(k, _)| *k) {
            self.spec_ramps.remove(&key);
        } else if let Some(key) = self.rim_cubes.iter().find(|(_, &t)| t == name).map(|(k, _)| *k) {
            self.rim_cubes.remove(&key);
        } else {
            return;
        }
        call!(glDeleteTextures(1, &name));
    }

    /// Whether `name` is one of celgl's textures (ramps, rim cube maps, screen copies).
    pub fn owns_texture(&self, name: u32) -> bool {
        name != 0
            && (self.weight_ramp == Some(name)
                || self.color_ramps.values().any(|&t| t == name)
                || self.spec_ramps.values().any(|&t| t == name)
                || self.rim_cubes.values().any(|&t| t == name)
                || self.screen_tex.iter().any(|t| t.0 == name))
    }

    /// The glow context (for building celgl's own programs).
    pub fn glow(&self) -> &glow::Context {
        &self.glow
    }

    /// A new texture name that the program has never used itself.
    pub fn new_texture_name(&self) -> Option<u32> {
        let mut names = [0u32; 8];
        call!(glGenTextures(names.len() as i32, names.as_mut_ptr()));
        let pick = names.iter().copied().find(|&n| n != 0 && !self.program_names.contains(&n));
        for n in names.iter().filter(|&&n| n != 0 && Some(n) != pick) {
            call!(glDeleteTextures(1, n));
        }
        pick
    }

    /// Makes a 1D RGBA texture, NEAREST and clamped to its edges. The program's unpack state is set aside for the upload and put back.
    fn upload(&self, texels: &[[u8; 4]], linear: bool) -> u32 {
        let g = &self.glow;
        let bytes: Vec<u8> = texels.iter().flatten().copied().collect();
        // SAFETY: plain GL calls on the current context with valid enums; the slice holds
        // exactly width * 4 bytes for an RGBA / UNSIGNED_BYTE image.
        unsafe {
            let Some(tex) = self.new_texture_name().and_then(std::num::NonZeroU32::new).map(glow::NativeTexture) else {
                return 0;
            };
            g.bind_texture(glow::TEXTURE_1D, Some(tex));
            // Smoothed borders (`border=`): the fine ramp's texels filtered linearly.
            let filter = if linear { glow::LINEAR } else { glow::NEAREST } as i32;
            g.tex_parameter_i32(glow::TEXTURE_1D, glow::TEXTURE_MIN_FILTER, filter);
            g.tex_parameter_i32(glow::TEXTURE_1D, glow::TEXTURE_MAG_FILTER, filter);
            g.tex_parameter_i32(glow::TEXTURE_1D, glow::TEXTURE_WRAP_S, glow::CLAMP_TO_EDGE as i32);
            let _unpack = UnpackDefaults::set(g, self.has_unpack_buffer);
            g.tex_image_1d(
                glow::TEXTURE_1D,
                0,
                glow::RGBA8 as i32,
                texels.len() as i32,
                0,
                glow::RGBA,
                glow::UNSIGNED_BYTE,
                Some(&bytes),
            );
            tex.0.get()
        }
    }
}

/// The pixel-transfer parameters that alter an RGBA upload, with their identity values:
/// GL_MAP_COLOR, then red, green, blue and alpha scale and bias.
const PIXEL_TRANSFER: [(u32, f32); 9] = [
    (e::MAP_COLOR, 0.0),
    (e::RED_SCALE, 1.0),
    (e::RED_BIAS, 0.0),
    (e::GREEN_SCALE, 1.0),
    (e::GREEN_BIAS, 0.0),
    (e::BLUE_SCALE, 1.0),
    (e::BLUE_BIAS, 0.0),
    (e::ALPHA_SCALE, 1.0),
    (e::ALPHA_BIAS, 0.0),
];

/// The unpack state an upload of celgl's reads (alignment, row length, skips, byte order, the
/// unpack buffer, and the pixel-transfer scale, bias and maps) set to GL's defaults; the
/// program's values put back on drop.
struct UnpackDefaults<'a> {
    g: &'a glow::Context,
    store: [(u32, i32); 5],
    transfer: [f32; PIXEL_TRANSFER.len()],
    pbo: i32,
}

impl<'a> UnpackDefaults<'a> {
    fn set(g: &'a glow::Context, has_unpack_buffer: bool) -> UnpackDefaults<'a> {
        let names = [
            glow::UNPACK_ALIGNMENT,
            glow::UNPACK_SKIP_PIXELS,
            glow::UNPACK_ROW_LENGTH,
            glow::UNPACK_SWAP_BYTES,
            glow::UNPACK_LSB_FIRST,
        ];
        // SAFETY: queries and settings of pixel-store state with valid enums on the current
        // context.
        let store = names.map(|p| (p, unsafe { g.get_parameter_i32(p) }));
        // SAFETY: as above.
        let pbo = if has_unpack_buffer { unsafe { g.get_parameter_i32(e::PIXEL_UNPACK_BUFFER_BINDING) } } else { 0 };
        if pbo != 0 {
            call!(glBindBuffer(e::PIXEL_UNPACK_BUFFER, 0));
        }
        for &(p, _) in &store {
            // SAFETY: as above.
            unsafe { g.pixel_store_i32(p, if p == glow::UNPACK_ALIGNMENT { 4 } else { 0 }) };
        }
        // Pixel transfer (scale, bias, colour maps) applies to texture uploads too.
        let mut transfer = [0f32; PIXEL_TRANSFER.len()];
        for (v, &(p, identity)) in transfer.iter_mut().zip(PIXEL_TRANSFER.iter()) {
            call!(glGetFloatv(p, v));
            if *v != identity {
                call!(glPixelTransferf(p, identity));
            }
        }
        UnpackDefaults { g, store, transfer, pbo }
    }
}

impl Drop for UnpackDefaults<'_> {
    fn drop(&mut self) {
        for &(p, v) in &self.store {
            // SAFETY: restoring a pixel-store value read from this context.
            unsafe { self.g.pixel_store_i32(p, v) };
        }
        for (&v, &(p, identity)) in self.transfer.iter().zip(PIXEL_TRANSFER.iter()) {
            if v != identity {
                call!(glPixelTransferf(p, v));
            }
        }
        if self.pbo != 0 {
            call!(glBindBuffer(e::PIXEL_UNPACK_BUFFER, self.pbo as u32));
        }
    }
}
