//! Toon ramps as data: a ramp is a list of bands over the signed diffuse term t = L.n, each
//! with a weight between the shadow colour (0) and the lit colour (1). The shim turns a ramp
//! into a 1D texture and maps t to a texture coordinate with [`Ramp::coord`]; nothing in the
//! hot path knows which style produced the ramp.

use crate::settings::{Settings, Style};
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
    /// The second ramp, over GL's specular term (N.H)^shininess: the specular colour from
    /// this threshold up (`specular=on`), none below.
    specular: Option<f32>,
    /// `border=W`: each boundary a linear ramp from one band's weight to the next over W
    /// (centred on it), in L.n units for the textures (sampled with linear filtering), in
    /// pixels per pixel; 0: hard.
    border: f32,
    /// What becomes of the band colours before the bands mix them (`shadow=`, `style=gooch`).
    tone: crate::tone::ToneMap,
    /// `rim=W`: the rim band where N.V < W, in its colour (None: the lit colour brightened
    /// halfway to white); drawn by the toon program only.
    rim: Option<(f32, Option<[u8; 3]>)>,
    /// `tints=`: the style's band starts (above -infinity) and each band's tint; a highlight
    /// band (from its start) is untinted.
    tints: Option<Tints>,
    /// `hatch=on`: Some(object space), drawn by the toon program only.
    hatch: Option<bool>,
}

/// `tints=` of a ramp: the style's band starts (above -infinity), each band's tint, and where
/// an untinted highlight band starts.
type Tints = (Vec<f32>, Vec<[f32; 3]>, Option<f32>);

/// Resolution of ramps with more than two bands, laid over t in [-2, 2]: boundaries are
/// exact to 4 / FINE_TEXELS in t, and texel 0 (t = -2, no light) is always shadow.
pub const FINE_TEXELS: usize = 1024;

/// The upper edge of the first texel of a fine ramp in t: below it is "no light" (t = -2),
/// always shadow.
pub const NO_LIGHT_EDGE: f32 = -2.0 + 4.0 / FINE_TEXELS as f32;

/// The largest band weight (a highlight factor): the weight textures hold weight / 4 at most.
pub const MAX_WEIGHT: f32 = 4.0;

impl Ramp {
    /// Builds the ramp for a style and threshold (the other settings at their defaults).
    pub fn new(style: Style, threshold: f32) -> Ramp {
        Ramp::from_settings(&Settings { style, threshold, ..Settings::default() })
    }

    /// Builds the ramp the settings describe: the style's bands (or `bands=N` equal ones), at
    /// `thresholds=` where given, then a diffuse highlight band from `highlight-threshold` up
    /// where `highlight=` is on. The default settings give exactly `Ramp::new(TwoTone, 0.5)`.
    pub fn from_settings(s: &Settings) -> Ramp {
        let th = if s.threshold.is_finite() { s.threshold.clamp(-1.0, 1.0) } else { 0.5 };
        let weights: Vec<f32> = match (s.bands, s.style) {
            (Some(n), _) => {
                let n = n.clamp(2, crate::settings::MAX_BANDS);
                (0..n).map(|i| i as f32 / (n - 1) as f32).collect()
            }
            (None, Style::TwoTone | Style::DarkComic) => vec![0.0, 1.0],
            (None, Style::ThreeTone) => vec![0.0, 0.5, 1.0],
            (None, Style::DoubleSource) => vec![1.0, 0.0, 1.0],
            (None, Style::Gooch) => {
                let n = crate::settings::GOOCH_BANDS;
                (0..n).map(|i| i as f32 / (n - 1) as f32).collect()
            }
        };
        let image = s.ramp_weights.as_ref().filter(|w| !w.is_empty());
        let weights = image.cloned().unwrap_or(weights);
        let given = s.thresholds.as_ref().filter(|t| t.len() + 1 == weights.len() && image.is_none());
        let starts: Vec<f32> = match (given, s.bands, s.style) {
            // The image: texel k of N from k / N, as the seed's map over max(L.n, 0).
            _ if image.is_some() => (1..weights.len()).map(|k| k as f32 / weights.len() as f32).collect(),
            (Some(t), _, _) => t.clone(),
            // Gooch: equal bands of (1 + L.n) / 2, band k from L.n = -1 + 2k / N.
            (None, _, Style::Gooch) => {
                let n = weights.len();
                (1..n).map(|k| -1.0 + 2.0 * k as f32 / n as f32).collect()
            }
            // The seed's map of N texels over L.n in [0, 1]: band k from k / N.
            (None, Some(_), _) => (1..weights.len()).map(|k| k as f32 / weights.len() as f32).collect(),
            (None, None, Style::TwoTone) => vec![th],
            (None, None, Style::DarkComic) => vec![0.75],
            (None, None, Style::ThreeTone) => vec![th, th + (1.0 - th) * 0.5],
            (None, None, Style::DoubleSource) => vec![-th.abs(), th.abs()],
        };
        let tints = s
            .tints
            .as_ref()
            .filter(|t| t.len() == weights.len() && image.is_none())
            .map(|t| (starts.clone(), t.iter().map(|c| c.map(|x| x as f32 / 255.0)).collect::<Vec<_>>()));
        let mut bands = vec![Band { start: f32::NEG_INFINITY, weight: weights[0] }];
        for (k, (&start, &weight)) in starts.iter().zip(&weights[1..]).enumerate() {
            // Neighbouring texels of one weight are one band (unless their tints differ).
            let new_tint = tints.as_ref().is_some_and(|(_, t)| t[k] != t[k + 1]);
            if bands.last().is_some_and(|b| b.weight != weight) || new_tint {
                bands.push(Band { start, weight });
            }
        }
        if let Some(k) = s.highlight.filter(|k| k.is_finite() && *k > 0.0) {
            let h = if s.highlight_threshold.is_finite() { s.highlight_threshold.clamp(-1.0, 1.0) } else { 0.9 };
            bands.retain(|b| b.start < h);
            bands.push(Band { start: h, weight: k.min(MAX_WEIGHT) });
        }
        let highlight_start = s.highlight.filter(|k| k.is_finite() && *k > 0.0).map(|_| {
            if s.highlight_threshold.is_finite() {
                s.highlight_threshold.clamp(-1.0, 1.0)
            } else {
                0.9
            }
        });
        if bands[0].weight != 0.0 {
            // No light at all (t = NO_LIGHT, -2: no normal, the light at the vertex) stays
            // shadow whatever the lowest band is: a band of its own below the first texel's
            // upper edge.
            bands[0].start = NO_LIGHT_EDGE;
            bands.insert(0, Band { start: f32::NEG_INFINITY, weight: 0.0 });
        }
        let border = if s.border.is_finite() { s.border.clamp(0.0, crate::settings::MAX_BORDER) } else { 0.0 };
        let mut r = if border > 0.0 {
            // Smoothed: always the fine layout, so the ramp between texels is the border's.
            let mut r = Ramp::from_bands_fine(bands);
            r.border = border;
            r
        } else {
            Ramp::from_bands(bands)
        };
        r.tone = crate::tone::ToneMap::of(s);
        r.hatch = s.hatch.then_some(s.hatch_object);
        r.tints = tints.map(|(starts, t)| (starts, t, highlight_start));
        r.rim = s.rim.filter(|w| w.is_finite() && *w > 0.0).map(|w| (w.min(1.0), s.rim_color));
        if s.specular {
            r.specular =
                Some(if s.specular_threshold.is_finite() { s.specular_threshold.clamp(0.0, 1.0) } else { 0.5 });
        }
        r
    }

    /// The border width (`border=`; 0: hard borders, NEAREST sampling).
    pub fn border(&self) -> f32 {
        self.border
    }

    /// The smoothed weight of the per-vertex textures: each boundary b a linear ramp from the
    /// weight below to the one above over [b - border/2, b + border/2] (the hard weight where
    /// the border is 0). Where zones overlap their steps add.
    pub fn smooth_weight(&self, t: f32) -> f32 {
        if self.border <= 0.0 {
            return self.weight(t);
        }
        if !(t > -2.0) {
            return self.bands[0].weight;
        }
        let mut w = self.bands[0].weight;
        for k in 1..self.bands.len() {
            let b = self.bands[k].start;
            let step = self.bands[k].weight - self.bands[k - 1].weight;
            if b == NO_LIGHT_EDGE {
                // The no-light band stays hard.
                if t >= b {
                    w += step;
                }
                continue;
            }
            w += step * ((t - b) / self.border + 0.5).clamp(0.0, 1.0);
        }
        w
    }

    /// The tone map of the band colours (the identity by default).
    pub fn tone(&self) -> crate::tone::ToneMap {
        self.tone
    }

    /// `hatch=on`: Some(strokes in object space), None without hatching.
    pub fn hatch(&self) -> Option<bool> {
        self.hatch
    }

    /// Whether the bands are tinted (`tints=`): the weight textures then hold a weight per
    /// channel.
    pub fn tinted(&self) -> bool {
        self.tints.is_some()
    }

    /// The tint at t (`tints=`; white without): the tint of the style's band holding t, white
    /// in a highlight band.
    pub fn tint(&self, t: f32) -> [f32; 3] {
        let Some((starts, tints, highlight)) = &self.tints else { return [1.0; 3] };
        if highlight.is_some_and(|h| t >= h) {
            return [1.0; 3];
        }
        tints[starts.iter().filter(|&&s| t >= s).count()]
    }

    /// The tint of each texel, from s = 0 to s = 1 (as [`Ramp::texel_weights`]).
    fn texel_tints(&self) -> Vec<[f32; 3]> {
        (0..self.texels)
            .map(|i| {
                let s_centre = (i as f32 + 0.5) / self.texels as f32;
                self.tint((s_centre - self.offset) / self.scale)
            })
            .collect()
    }

    /// The rim band (`rim=`): its width in N.V and its colour (None: the lit colour
    /// brightened halfway to white).
    pub fn rim(&self) -> Option<(f32, Option<[u8; 3]>)> {
        self.rim
    }

    /// The specular ramp's threshold in (N.H)^shininess, when specular highlights are on.
    pub fn specular(&self) -> Option<f32> {
        self.specular
    }

    /// Builds a ramp from bands (sorted by start). Two bands use a two-texel texture with the
    /// boundary exactly at the texel edge s = 0.5 and the band interiors near texel centres;
    /// more bands use [`FINE_TEXELS`] texels over t in [-2, 2].
    pub fn from_bands(bands: Vec<Band>) -> Ramp {
        assert!(!bands.is_empty());
        if bands.len() == 2 {
            // s = 0.5 + (t - th) / 2: t = th lands on the texel edge, t = th +- 0.5 on centres.
            let th = bands[1].start;
            Ramp::mapped(bands, 2, 0.5, 0.5 - th * 0.5)
        } else {
            Ramp::from_bands_fine(bands)
        }
    }

    /// A ramp of [`FINE_TEXELS`] texels over t in [-2, 2], whatever the band count.
    fn from_bands_fine(bands: Vec<Band>) -> Ramp {
        assert!(!bands.is_empty());
        Ramp::mapped(bands, FINE_TEXELS, 0.25, 0.5)
    }

    /// A ramp of `bands` in a texture of `texels`, coordinate `scale * t + offset`, without
    /// the extras (specular, border, tone map, rim, tints, hatching) the settings add.
    fn mapped(bands: Vec<Band>, texels: usize, scale: f32, offset: f32) -> Ramp {
        Ramp {
            bands,
            texels,
            scale,
            offset,
            specular: None,
            border: 0.0,
            tone: Default::default(),
            rim: None,
            tints: None,
            hatch: None,
        }
    }

    /// The bands.
    pub fn bands(&self) -> &[Band] {
        &self.bands
    }

    /// What the weight textures' texels are multiplied by to give the weight: 1 for ramps
    /// whose weights stay in [0, 1] (the texel is the weight), else 2 or 4 (a highlight band
    /// above the lit colour: the texel holds weight / scale, and the CPU path scales with
    /// GL_COMBINE's RGB_SCALE, which takes only 1, 2 and 4).
    pub fn weight_scale(&self) -> f32 {
        let top = self.bands.iter().map(|b| b.weight).fold(0.0f32, f32::max);
        if top <= 1.0 {
            1.0
        } else if top <= 2.0 {
            2.0
        } else {
            4.0
        }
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
                let t = (s_centre - self.offset) / self.scale;
                if i == 0 {
                    self.bands[0].weight // no light: never part of a border
                } else {
                    self.smooth_weight(t)
                }
            })
            .collect()
    }

    /// RGBA8 texels mixing the shadow and lit colours by each texel's weight.
    pub fn color_texels(&self, shadow: Vec3, lit: Vec3) -> Vec<[u8; 4]> {
        let tints = self.texel_tints();
        self.texel_weights()
            .into_iter()
            .zip(tints)
            .map(|(w, tint)| {
                let c = shadow + (lit - shadow) * Vec3::from(tint) * w;
                [to_u8(c.x), to_u8(c.y), to_u8(c.z), 255]
            })
            .collect()
    }

    /// RGBA8 texels holding the weight divided by [`Ramp::weight_scale`] (for per-vertex
    /// colours: the shim draws C_s + weight * (C_i - C_s) with the weight from this texture).
    pub fn weight_texels(&self) -> Vec<[u8; 4]> {
        let scale = self.weight_scale();
        let tints = self.texel_tints();
        self.texel_weights()
            .into_iter()
            .zip(tints)
            .map(|(w, tint)| {
                let w = if scale == 1.0 { w } else { w / scale };
                if self.tints.is_none() {
                    let v = to_u8(w);
                    return [v, v, v, 255];
                }
                [to_u8(w * tint[0]), to_u8(w * tint[1]), to_u8(w * tint[2]), 255]
            })
            .collect()
    }
}

/// The most texels `ramp-image` takes: the fine ramp has 256 over L.n in [0, 1].
pub const MAX_IMAGE_TEXELS: usize = FINE_TEXELS / 4;

/// The weights of a ramp image's first row of RGBA texels: each texel's grey level (the mean
/// of red, green and blue) from 0 (shadow) to 1 (lit). Why not, for a row that is empty or
/// longer than [`MAX_IMAGE_TEXELS`].
pub fn image_weights(row: &[[u8; 4]]) -> Result<Vec<f32>, String> {
    if row.is_empty() || row.len() > MAX_IMAGE_TEXELS {
        return Err(format!("{} texels wide (valid: 1 to {MAX_IMAGE_TEXELS})", row.len()));
    }
    Ok(row.iter().map(|p| (p[0] as f32 + p[1] as f32 + p[2] as f32) / (3.0 * 255.0)).collect())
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

    fn ramp_of(list: &str) -> Ramp {
        let (s, e) = Settings::load(Some(list.as_bytes()), None);
        assert!(e.is_empty(), "{e:?}");
        Ramp::from_settings(&s)
    }

    /// Every ramp's texture gives the exact weight away from its boundaries: NEAREST sampling
    /// moves a boundary by at most half a texel, 2 / FINE_TEXELS in t on fine ramps.
    fn texture_agrees(r: &Ramp) {
        let half = 2.0 / FINE_TEXELS as f32 + 1e-6;
        let starts: Vec<f32> = r.bands()[1..].iter().map(|b| b.start).collect();
        for i in 0..=4000 {
            let t = -2.0 + i as f32 * 0.001;
            if starts.iter().any(|&b| (t - b).abs() <= half) {
                continue;
            }
            let want = r.weight(t);
            let tex_w = r.weight_texels()[((r.coord(t) * r.texel_count() as f32) as usize).min(r.texel_count() - 1)][0];
            assert_eq!(r.weight_at_coord(r.coord(t)), want, "t = {t}");
            // The weight texels hold weight / scale, rounded to a byte.
            assert!((tex_w as f32 / 255.0 * r.weight_scale() - want).abs() <= 0.5 / 255.0 * r.weight_scale() + 1e-6);
        }
    }

    #[test]
    fn default_settings_give_the_two_tone_ramp_unchanged() {
        let r = Ramp::from_settings(&Settings::default());
        assert_eq!(r, Ramp::new(Style::TwoTone, 0.5));
        assert_eq!(r.bands(), &[Band { start: f32::NEG_INFINITY, weight: 0.0 }, Band { start: 0.5, weight: 1.0 }]);
        assert_eq!((r.texel_count(), r.coord_map(), r.weight_scale()), (2, (0.5, 0.25), 1.0));
        assert_eq!(r.weight_texels(), vec![[0, 0, 0, 255], [255, 255, 255, 255]]);
    }

    #[test]
    fn dark_comic_is_lit_only_from_three_quarters() {
        let r = ramp_of("style=dark-comic");
        assert_eq!(r.texel_count(), 2);
        assert_eq!(r.coord(0.75), 0.5);
        assert_eq!((r.weight(0.7499), r.weight(0.75), r.weight(1.0)), (0.0, 1.0, 1.0));
        texture_agrees(&r);
    }

    #[test]
    fn double_source_lights_both_ends_and_never_no_light() {
        let r = ramp_of("style=double-source");
        for (t, w) in [(-1.0, 1.0), (-0.5, 0.0), (-0.51, 1.0), (0.0, 0.0), (0.49, 0.0), (0.5, 1.0), (1.0, 1.0)] {
            assert_eq!(r.weight(t), w, "t = {t}");
        }
        // No light (no normal, the light at the vertex) is shadow, in the texture too.
        assert_eq!(r.weight(crate::toon::NO_LIGHT), 0.0);
        assert_eq!(r.weight_at_coord(r.coord(crate::toon::NO_LIGHT)), 0.0);
        assert_eq!(r.weight_at_coord(r.coord(f32::NAN)), 0.0);
        texture_agrees(&r);
        let r = ramp_of("style=double-source,thresholds=-0.2:0.6");
        assert_eq!((r.weight(-0.21), r.weight(-0.2), r.weight(0.59), r.weight(0.6)), (1.0, 0.0, 0.0, 1.0));
    }

    #[test]
    fn n_equal_bands_follow_the_seeds_texel_map_or_the_thresholds() {
        let r = ramp_of("bands=4");
        let w: Vec<(f32, f32)> = r.bands().iter().map(|b| (b.start, b.weight)).collect();
        assert_eq!(w, vec![(f32::NEG_INFINITY, 0.0), (0.25, 1.0 / 3.0), (0.5, 2.0 / 3.0), (0.75, 1.0)]);
        texture_agrees(&r);
        let r = ramp_of("bands=3,thresholds=-0.3:0.4");
        assert_eq!((r.weight(-0.31), r.weight(-0.3), r.weight(0.4)), (0.0, 0.5, 1.0));
        texture_agrees(&r);
        let r = ramp_of("bands=2");
        assert_eq!(r, Ramp::new(Style::TwoTone, 0.5), "two equal bands are the seed's map");
        let r = ramp_of("style=three-tone,thresholds=0.1:0.2");
        assert_eq!((r.weight(0.09), r.weight(0.1), r.weight(0.2)), (0.0, 0.5, 1.0));
    }

    #[test]
    fn highlight_band_brightens_the_lit_end() {
        let r = ramp_of("highlight=1.3,highlight-threshold=0.9");
        assert_eq!((r.weight(0.0), r.weight(0.6), r.weight(0.8999), r.weight(0.9)), (0.0, 1.0, 1.0, 1.3));
        assert_eq!(r.weight_scale(), 2.0);
        assert_eq!(r.weight_texels()[FINE_TEXELS - 1][0], to_u8(0.65));
        texture_agrees(&r);
        // The highlight replaces the bands it covers.
        let r = ramp_of("bands=4,highlight=3,highlight-threshold=0.6");
        let w: Vec<f32> = r.bands().iter().map(|b| b.weight).collect();
        assert_eq!(w, vec![0.0, 1.0 / 3.0, 2.0 / 3.0, 3.0]);
        assert_eq!(r.weight_scale(), 4.0);
        texture_agrees(&r);
        // Below 1, a darker band.
        assert_eq!(ramp_of("highlight=0.5").weight_scale(), 1.0);
    }

    #[test]
    fn the_specular_ramp_is_off_unless_asked_for() {
        assert_eq!(Ramp::from_settings(&Settings::default()).specular(), None);
        assert_eq!(ramp_of("specular=on").specular(), Some(0.5));
        let r = ramp_of("specular=on,specular-threshold=0.7,style=dark-comic");
        assert_eq!(r.specular(), Some(0.7));
        assert_eq!(r.bands(), Ramp::new(Style::DarkComic, 0.5).bands(), "the diffuse bands are the style's");
    }

    #[test]
    fn borders_are_linear_ramps_in_the_fine_texture() {
        let r = ramp_of("border=0.2");
        assert_eq!((r.texel_count(), r.border()), (FINE_TEXELS, 0.2));
        for (t, w) in [(0.0, 0.0), (0.4, 0.0), (0.45, 0.25), (0.5, 0.5), (0.55, 0.75), (0.6, 1.0), (1.0, 1.0)] {
            assert!((r.smooth_weight(t) - w).abs() < 1e-5, "t = {t}: {}", r.smooth_weight(t));
        }
        let tex = r.texel_weights();
        assert!(tex.windows(2).all(|p| p[0] <= p[1]), "monotone");
        assert_eq!(tex[0], 0.0);
        // The hard weight (the split path's) is unchanged; the default stays hard.
        assert_eq!((r.weight(0.49), r.weight(0.5)), (0.0, 1.0));
        assert_eq!(Ramp::from_settings(&Settings::default()).border(), 0.0);
        // Double source: both borders smoothed, no light stays hard shadow.
        let r = ramp_of("style=double-source,border=0.1");
        assert!((r.smooth_weight(-0.5) - 0.5).abs() < 1e-5 && (r.smooth_weight(0.5) - 0.5).abs() < 1e-5);
        assert_eq!(
            (r.smooth_weight(0.0), r.smooth_weight(-1.0), r.smooth_weight(crate::toon::NO_LIGHT)),
            (0.0, 1.0, 0.0)
        );
        assert_eq!(r.texel_weights()[0], 0.0);
    }

    #[test]
    fn tints_scale_each_bands_weight_texels_per_channel() {
        let r = ramp_of("bands=3,tints=ffffff:80ff80:ffc080,highlight=1.5,highlight-threshold=0.9");
        assert!(r.tinted());
        assert_eq!(
            (r.tint(0.0), r.tint(0.5), r.tint(0.8), r.tint(0.95)),
            ([1.0; 3], [128.0 / 255.0, 1.0, 128.0 / 255.0], [1.0, 192.0 / 255.0, 128.0 / 255.0], [1.0; 3])
        );
        let tex = r.weight_texels();
        let at = |t: f32| tex[((r.coord(t) * r.texel_count() as f32) as usize).min(r.texel_count() - 1)];
        // Weight 0.5 (stored / 2) tinted (0.5, 1, 0.5); weight 1 (/ 2) tinted (1, 0.75, 0.5).
        assert_eq!(at(0.5), [to_u8(0.25 * 128.0 / 255.0), to_u8(0.25), to_u8(0.25 * 128.0 / 255.0), 255]);
        assert_eq!(at(0.8), [to_u8(0.5), to_u8(0.5 * 192.0 / 255.0), to_u8(0.5 * 128.0 / 255.0), 255]);
        assert_eq!(at(0.95), [to_u8(0.75), to_u8(0.75), to_u8(0.75), 255], "the highlight untinted");
        // Untinted ramps are as before.
        assert!(!Ramp::from_settings(&Settings::default()).tinted());
    }

    #[test]
    fn an_image_row_is_the_seeds_map_over_l_dot_n() {
        let grey = |g: u8| [g, g, g, 255];
        let w = image_weights(&[grey(0), grey(0), grey(0), grey(255)]).expect("four texels");
        let mut s = Settings { ramp_weights: Some(w), ..Settings::default() };
        let r = Ramp::from_settings(&s);
        assert_eq!(r.bands(), Ramp::new(Style::DarkComic, 0.5).bands(), "three of four texels shadow: dark comic");
        s.ramp_weights = image_weights(&[grey(0), grey(85), grey(170), grey(255)]).ok();
        let (b, _) = Settings::load(Some(b"bands=4"), None);
        assert_eq!(Ramp::from_settings(&s).bands(), Ramp::from_settings(&b).bands(), "a gradient: equal bands");
        // The image replaces the style and its thresholds; highlights still apply.
        s.style = Style::DoubleSource;
        s.thresholds = Some(vec![0.1, 0.2]);
        s.highlight = Some(2.0);
        let r = Ramp::from_settings(&s);
        assert_eq!((r.weight(0.3), r.weight(0.95)), (1.0 / 3.0, 2.0));
        assert!((image_weights(&[[255, 0, 0, 255]]).expect("one")[0] - 1.0 / 3.0).abs() < 1e-6, "the grey level");
        assert!(image_weights(&[]).is_err() && image_weights(&[grey(1); 257]).is_err());
    }
}
