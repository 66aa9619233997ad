//! Tone maps: what becomes of the two band colours, the shadow C_s and the lit C_i, before the
//! ramp mixes them. The ramp ([`crate::ramp`]) decides each band's weight w; a tone map
//! replaces the pair (C_s, C_i) by another, and every band is then C_s' + w (C_i' - C_s').
//! Every path applies the same map: the split and CPU-ramp paths to the colours they compute
//! ([`ToneMap::apply`]), the toon program in GLSL generated from the same arithmetic
//! ([`ToneMap::glsl`]). The identity (the default settings) changes nothing anywhere.
//!
//! - `shadow=darker:F`: programs that leave every ambient term at zero get a black shadow
//!   band from the seed's Equation 5 (antmaze, tangram, billard-gl's cue ball). The shadow is
//!   taken as at least F times the lit colour, per channel: C_s' = max(C_s, F C_i). Where the
//!   ambient terms give black that is exactly F C_i, the seed's "most often a darker version"
//!   of the lit colour; where they give a colour already brighter, nothing changes; and in
//!   between it does not jump (a program with a faint ambient gets the same as one with none).
//!   The same idea for a lit colour that saturates to white (every channel clamped at 1, the
//!   material's hue lost): it is taken as the shadow colour's hue at full brightness,
//!   C_i' = C_s / max(C_s), where the shadow has any colour (else it stays white); this comes
//!   first, so the shadow floor then follows the new lit colour.
//! - `style=gooch`: the warm-to-cool tone of Gooch et al. 1998 ("A Non-Photorealistic Lighting
//!   Model for Automatic Technical Illustration", SIGGRAPH '98, equation 2), with k_d the
//!   diffuse part the lights give the material, D = C_i - C_s (the material's diffuse colour
//!   times the lights' diffuse): cool = (0, 0, b) + alpha D, warm = (y, y, 0) + beta D, with the
//!   paper's b = y = 0.4, alpha = 0.2, beta = 0.6, each clamped; the ramp then goes from cool
//!   to warm by (1 + L.n) / 2 in equal bands ([`crate::ramp`]).
//!
//! With several lights (each its own band, `crate::toon::LightColors`) the map keeps each
//! channel's place between the no-light colour and the all-lit colour: with C_s the colour with
//! every weight 0 and C_i the colour with every weight 1, a colour C becomes
//! C_s' + W (C_i' - C_s') with W = (C - C_s) / (C_i - C_s) per channel (0 where C_i = C_s). With
//! one light this is exactly the two-colour form.

use glam::Vec3;

/// The Gooch cool colour's blue and warm colour's yellow (the paper's b and y).
pub const GOOCH_BLUE: f32 = 0.4;
/// The paper's y.
pub const GOOCH_YELLOW: f32 = 0.4;
/// The paper's alpha: how much of the diffuse colour the cool end keeps.
pub const GOOCH_ALPHA: f32 = 0.2;
/// The paper's beta: how much the warm end keeps.
pub const GOOCH_BETA: f32 = 0.6;

/// The map from the band colours (C_s, C_i) to the ones the ramp mixes.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ToneMap {
    /// `shadow=darker:F`: the shadow at least F times the lit colour (and a white lit colour
    /// from the shadow's hue).
    pub darker: Option<f32>,
    /// `style=gooch`: cool to warm.
    pub gooch: bool,
}

impl ToneMap {
    /// From the settings.
    pub fn of(s: &crate::settings::Settings) -> ToneMap {
        ToneMap {
            darker: s.shadow_darker.filter(|f| f.is_finite() && *f > 0.0).map(|f| f.min(1.0)),
            gooch: s.style == crate::settings::Style::Gooch,
        }
    }

    /// Whether the map changes nothing.
    pub fn is_identity(&self) -> bool {
        self.darker.is_none() && !self.gooch
    }

    /// The pair the ramp mixes, from the clamped band colours.
    #[inline]
    pub fn apply(&self, cs: Vec3, ci: Vec3) -> (Vec3, Vec3) {
        let (mut cs, mut ci) = (cs, ci);
        if self.gooch {
            let d = ci - cs;
            cs = (Vec3::new(0.0, 0.0, GOOCH_BLUE) + d * GOOCH_ALPHA).clamp(Vec3::ZERO, Vec3::ONE);
            ci = (Vec3::new(GOOCH_YELLOW, GOOCH_YELLOW, 0.0) + d * GOOCH_BETA).clamp(Vec3::ZERO, Vec3::ONE);
        }
        if let Some(f) = self.darker {
            let m = cs.max_element();
            if ci.min_element() >= 1.0 && m > 0.0 {
                ci = cs / m;
            }
            cs = cs.max(ci * f);
        }
        (cs, ci)
    }

    /// A colour `c` of the several-lights formula, with `cs` the colour where every weight is
    /// 0 and `ci` where every weight is 1 (all clamped): mapped as the module says.
    #[inline]
    pub fn apply_between(&self, c: Vec3, cs: Vec3, ci: Vec3) -> Vec3 {
        let (s2, i2) = self.apply(cs, ci);
        let d = ci - cs;
        let w = Vec3::select(d.cmpgt(Vec3::ZERO), (c - cs) / d, Vec3::ZERO);
        (s2 + w * (i2 - s2)).clamp(Vec3::ZERO, Vec3::ONE)
    }

    /// GLSL statements that map the vec3 locals `cs` and `ci` in place (the arithmetic of
    /// [`ToneMap::apply`]); empty for the identity.
    pub fn glsl(&self, cs: &str, ci: &str) -> String {
        let mut out = String::new();
        if self.gooch {
            out.push_str(&format!(
                "    {{ vec3 gd = {ci} - {cs};\n\
                 \x20     {cs} = clamp(vec3(0.0, 0.0, {GOOCH_BLUE:?}) + gd * {GOOCH_ALPHA:?}, 0.0, 1.0);\n\
                 \x20     {ci} = clamp(vec3({GOOCH_YELLOW:?}, {GOOCH_YELLOW:?}, 0.0) + gd * {GOOCH_BETA:?}, 0.0, 1.0); }}\n"
            ));
        }
        if let Some(f) = self.darker {
            out.push_str(&format!(
                "    {{ float sm = max({cs}.r, max({cs}.g, {cs}.b));\n\
                 \x20     if (all(greaterThanEqual({ci}, vec3(1.0))) && sm > 0.0) {ci} = {cs} / sm;\n\
                 \x20     {cs} = max({cs}, {ci} * {f:?}); }}\n"
            ));
        }
        out
    }

    /// GLSL statements mapping the vec3 `c` between `cs` and `ci` ([`ToneMap::apply_between`]);
    /// `cs` and `ci` are changed too.
    pub fn glsl_between(&self, c: &str, cs: &str, ci: &str) -> String {
        if self.is_identity() {
            return String::new();
        }
        format!(
            "    {{ vec3 td = {ci} - {cs};\n\
             \x20     vec3 tw = vec3(td.r > 0.0 ? ({c}.r - {cs}.r) / td.r : 0.0, td.g > 0.0 ? ({c}.g - {cs}.g) / td.g : 0.0, td.b > 0.0 ? ({c}.b - {cs}.b) / td.b : 0.0);\n\
             {}\
             \x20     {c} = clamp({cs} + tw * ({ci} - {cs}), 0.0, 1.0); }}\n",
            self.glsl(cs, ci)
        )
    }
}

/// The band colours `c` (shadow, lit, alpha) under the tone map (the CPU paths' form).
#[inline]
pub fn toned(tone: &ToneMap, c: (Vec3, Vec3, f32)) -> (Vec3, Vec3, f32) {
    if tone.is_identity() {
        return c;
    }
    let (cs, ci) = tone.apply(c.0, c.1);
    (cs, ci, c.2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_identity_changes_nothing() {
        let t = ToneMap::default();
        assert!(t.is_identity() && t.glsl("cs", "ci").is_empty() && t.glsl_between("c", "cs", "ci").is_empty());
        let (cs, ci) = (Vec3::new(0.1, 0.2, 0.3), Vec3::new(0.5, 0.6, 1.0));
        assert_eq!(t.apply(cs, ci), (cs, ci));
    }

    #[test]
    fn a_black_shadow_becomes_a_darker_lit_colour_and_white_takes_the_shadows_hue() {
        let t = ToneMap { darker: Some(0.4), gooch: false };
        let (cs, ci) = t.apply(Vec3::ZERO, Vec3::new(1.0, 0.5, 0.25));
        assert_eq!((cs, ci), (Vec3::new(0.4, 0.2, 0.1), Vec3::new(1.0, 0.5, 0.25)));
        // A shadow already brighter is kept.
        assert_eq!(t.apply(Vec3::splat(0.5), Vec3::ONE).0, Vec3::splat(0.5));
        // White lit: the shadow's hue at full brightness, then the floor under it.
        let (cs, ci) = t.apply(Vec3::new(0.2, 0.1, 0.05), Vec3::ONE);
        assert_eq!(ci, Vec3::new(1.0, 0.5, 0.25));
        assert!((cs - Vec3::new(0.4, 0.2, 0.1)).abs().max_element() < 1e-6);
        // Black and white: a grey shadow under white.
        assert_eq!(t.apply(Vec3::ZERO, Vec3::ONE), (Vec3::splat(0.4), Vec3::ONE));
    }

    #[test]
    fn gooch_goes_from_cool_to_warm() {
        let t = ToneMap { darker: None, gooch: true };
        let (cs, ci) = t.apply(Vec3::splat(0.1), Vec3::new(0.6, 0.6, 0.1));
        assert!((cs - Vec3::new(0.1, 0.1, 0.4)).abs().max_element() < 1e-6, "{cs}");
        assert!((ci - Vec3::new(0.7, 0.7, 0.0)).abs().max_element() < 1e-6, "{ci}");
    }

    #[test]
    fn between_is_the_pair_form_for_a_mix() {
        let t = ToneMap { darker: Some(0.5), gooch: true };
        let (cs, ci) = (Vec3::new(0.1, 0.0, 0.2), Vec3::new(0.9, 0.5, 0.2));
        let (s2, i2) = t.apply(cs, ci);
        for w in [0.0f32, 0.3, 1.0] {
            let c = cs + (ci - cs) * w;
            let want = s2 + (i2 - s2) * Vec3::new(w, w, 0.0);
            assert!((t.apply_between(c, cs, ci) - want).abs().max_element() < 1e-6);
        }
    }
}
