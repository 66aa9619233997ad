//! Toon ramps as data: a ramp is a list of bands over the signed diffuse term t = L.n, each
//! with a weight between the shadow colour (0) and the lit colour (1). The shim turns a ramp
//! into a 1D texture and maps t to a texture coordinate with [`Ramp::coord`]; nothing in the
//! hot path knows which style produced the ramp.

use crate::settings::Style;
use glam::Vec3;

/// One band: from `start` (in t = L.n units) up to the next band's start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Band {
    /// Lowest t in this band (the first band starts at -infinity; its `start` is ignored).
    pub start: f32,
    /// 0 = shadow colour C_s, 1 = lit colour C_i, between: a mix.
    pub weight: f32,
}

/// A ramp: bands in increasing `start`, plus the texture layout that realises them exactly.
#[derive(Clone, Debug, PartialEq)]
pub struct Ramp {
    bands: Vec<Band>,
    /// Number of texels of the ramp texture.
    texels: usize,
    /// Texture coordinate s = t * scale + offset.
    scale: f32,
    offset: f32,
}

/// Resolution of ramps with more than two bands, laid over t in [-2, 2]: boundaries are
/// exact to 4 / FINE_TEXELS in t, and texel 0 (t = -2, no light) is always shadow.
pub const FINE_TEXELS: usize = 1024;

impl Ramp {
    /// Builds the ramp for a style and threshold.
    pub fn new(style: Style, threshold: f32) -> Ramp {
        let th = if threshold.is_finite() { threshold.clamp(-1.0, 1.0) } else { 0.5 };
        let bands = match style {
            Style::TwoTone => vec![Band { start: f32::NEG_INFINITY, weight: 0.0 }, Band { start: th, weight: 1.0 }],
            Style::ThreeTone => {
                let hi = th + (1.0 - th) * 0.5;
                vec![
                    Band { start: f32::NEG_INFINITY, weight: 0.0 },
                    Band { start: th, weight: 0.5 },
                    Band { start: hi, weight: 1.0 },
                ]
            }
        };
        Ramp::from_bands(bands)
    }

    /// Builds a ramp from bands (sorted by start). Two bands use a two-texel texture with the
    /// boundary exactly at the texel edge s = 0.5 and the band interiors near texel centres;
    /// more bands use [`FINE_TEXELS`] texels over t in [-2, 2].
    pub fn from_bands(bands: Vec<Band>) -> Ramp {
        assert!(!bands.is_empty());
        if bands.len() == 2 {
            // s = 0.5 + (t - th) / 2: t = th lands on the texel edge, t = th +- 0.5 on centres.
            let th = bands[1].start;
            Ramp { bands, texels: 2, scale: 0.5, offset: 0.5 - th * 0.5 }
        } else {
            Ramp { bands, texels: FINE_TEXELS, scale: 0.25, offset: 0.5 }
        }
    }

    /// The bands.
    pub fn bands(&self) -> &[Band] {
        &self.bands
    }

    /// The texture coordinate for a signed diffuse term t. Finite for every input: NaN maps to
    /// the shadow end. The texture clamps to its edges, so |t| > 1 needs no special case.
    #[inline]
    pub fn coord(&self, t: f32) -> f32 {
        let t = if t.is_nan() { -2.0 } else { t.clamp(-2.0, 2.0) };
        t * self.scale + self.offset
    }

    /// The (scale, offset) of [`Ramp::coord`]: s = t * scale + offset.
    pub fn coord_map(&self) -> (f32, f32) {
        (self.scale, self.offset)
    }

    /// The band weight the texture gives at coordinate s (what NEAREST sampling with
    /// CLAMP_TO_EDGE returns): used by tests and by CPU fallbacks.
    pub fn weight_at_coord(&self, s: f32) -> f32 {
        let i = ((s * self.texels as f32).floor() as isize).clamp(0, self.texels as isize - 1) as usize;
        self.texel_weights()[i]
    }

    /// The band weight for a signed diffuse term, decided exactly (no texture). At or below
    /// -2 (no light) it is always the first band.
    pub fn weight(&self, t: f32) -> f32 {
        let mut w = self.bands[0].weight;
        if !(t > -2.0) {
            return w;
        }
        for b in &self.bands[1..] {
            if t >= b.start {
                w = b.weight;
            }
        }
        w
    }

    /// Number of texels of the texture.
    pub fn texel_count(&self) -> usize {
        self.texels
    }

    /// The weight of each texel, from s = 0 to s = 1.
    pub fn texel_weights(&self) -> Vec<f32> {
        (0..self.texels)
            .map(|i| {
                let s_centre = (i as f32 + 0.5) / self.texels as f32;
                self.weight((s_centre - self.offset) / self.scale)
            })
            .collect()
    }

    /// RGBA8 texels mixing the shadow and lit colours by each texel's weight.
    pub fn color_texels(&self, shadow: Vec3, lit: Vec3) -> Vec<[u8; 4]> {
        self.texel_weights()
            .into_iter()
            .map(|w| {
                let c = shadow + (lit - shadow) * w;
                [to_u8(c.x), to_u8(c.y), to_u8(c.z), 255]
            })
            .collect()
    }

    /// RGBA8 texels holding the weight itself (for per-vertex colours: the shim draws
    /// C_s + weight * (C_i - C_s) with the weight from this texture).
    pub fn weight_texels(&self) -> Vec<[u8; 4]> {
        self.texel_weights()
            .into_iter()
            .map(|w| {
                let v = to_u8(w);
                [v, v, v, 255]
            })
            .collect()
    }
}

/// Converts a colour channel to a byte as GL does for unsigned normalized values (clamped,
/// rounded to nearest).
pub fn to_u8(c: f32) -> u8 {
    if c.is_nan() {
        return 0;
    }
    (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_tone_boundary_is_at_threshold_and_on_a_texel_edge() {
        for th in [0.5f32, 0.0, 0.3, -0.7, 0.95] {
            let r = Ramp::new(Style::TwoTone, th);
            assert_eq!(r.texel_count(), 2);
            assert_eq!(r.coord(th), 0.5);
            assert_eq!(r.weight_at_coord(r.coord(th + 1e-3)), 1.0);
            assert_eq!(r.weight_at_coord(r.coord(th - 1e-3)), 0.0);
        }
        let r = Ramp::new(Style::TwoTone, 0.5);
        // The seed's t = 1 and t = 0 fall on texel centres for the default threshold.
        assert_eq!(r.coord(1.0), 0.75);
        assert_eq!(r.coord(0.0), 0.25);
    }

    #[test]
    fn coord_is_finite_for_any_input() {
        let r = Ramp::new(Style::TwoTone, 0.5);
        for t in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e38, -1e38, 0.0] {
            assert!(r.coord(t).is_finite());
        }
        assert_eq!(r.weight_at_coord(r.coord(f32::NAN)), 0.0);
    }

    #[test]
    fn color_texels_are_shadow_then_lit() {
        let r = Ramp::new(Style::TwoTone, 0.5);
        let t = r.color_texels(Vec3::new(0.1, 0.2, 0.3), Vec3::new(1.0, 0.5, 2.0));
        assert_eq!(t, vec![[26, 51, 77, 255], [255, 128, 255, 255]]);
    }

    #[test]
    fn three_tone_has_three_weights_in_order() {
        let r = Ramp::new(Style::ThreeTone, 0.4);
        assert_eq!(r.weight(0.0), 0.0);
        assert_eq!(r.weight(0.5), 0.5);
        assert_eq!(r.weight(0.95), 1.0);
        let w = r.texel_weights();
        assert_eq!(w.len(), FINE_TEXELS);
        assert!(w.windows(2).all(|p| p[0] <= p[1]));
        assert_eq!(r.weight_at_coord(r.coord(0.45)), 0.5);
    }
}
