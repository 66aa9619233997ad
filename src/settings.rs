//! Settings: parsed from `CELGL_CONFIG` (comma-separated `key=value`) and an optional file named
//! by `CELGL_CONFIG_FILE` (one `key=value` a line, `#` comments). `CELGL_CONFIG` wins.
//!
//! Bad input never stops the host: each unknown key or value yields one message naming it and
//! the valid choices, and that setting keeps its default.

use std::fmt;

/// The ramp styles: each is data (a list of bands), see [`crate::ramp`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// Shadow and lit colour, split at `threshold` (the seed's algorithm).
    TwoTone,
    /// Shadow, a half-lit middle band, and lit.
    ThreeTone,
    /// The seed's 'dark comic' map (three of four texels shadow): lit only where L.n >= 0.75.
    DarkComic,
    /// The seed's double-source map (both ends lit, shadow in the middle): lit where
    /// |L.n| >= threshold, as if a second light shone from the opposite side (after Hogarth).
    DoubleSource,
    /// Gooch et al. 1998's warm-to-cool tone: from a cool colour (blue plus a fifth of the
    /// diffuse) to a warm one (yellow plus three fifths) by (1 + L.n) / 2, in `bands=N` equal
    /// bands (4 by default; see [`crate::tone`]).
    Gooch,
}

impl Style {
    /// Every style's setting name, for messages and `--help`.
    pub const NAMES: &'static [&'static str] = &["two-tone", "three-tone", "dark-comic", "double-source", "gooch"];

    fn parse(s: &str) -> Option<Style> {
        match s {
            "two-tone" => Some(Style::TwoTone),
            "three-tone" => Some(Style::ThreeTone),
            "dark-comic" => Some(Style::DarkComic),
            "double-source" => Some(Style::DoubleSource),
            "gooch" => Some(Style::Gooch),
            _ => None,
        }
    }

    /// How many bands the style has (what `thresholds=` must give one less of).
    pub fn band_count(self) -> usize {
        match self {
            Style::TwoTone | Style::DarkComic => 2,
            Style::ThreeTone | Style::DoubleSource => 3,
            Style::Gooch => GOOCH_BANDS,
        }
    }
}

/// How ink outlines are drawn (see `crate::ink`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutlineMethod {
    /// Back faces as wide lines: exact on any mesh, whatever its normals.
    Lines,
    /// Back faces filled, pushed out along their normals in screen space (an inverted hull):
    /// cheaper, but needs smooth normals (hard edges open gaps); display lists and arrays
    /// only, immediate mode keeps lines.
    Hull,
    /// Edges found in the depth buffer at swap time and drawn into the frame before it is
    /// shown (`outline-finish` also at glFinish, for OSMesa programs, which never swap).
    Screen,
    /// The silhouette edges only (`crate::ink::silhouette_edges`: edges between a front and a
    /// back face, found on the CPU from the triangles celgl sees), drawn as the same wide
    /// lines: the pixels of `Lines` on a closed mesh, without drawing the geometry again. The
    /// default: on the vertex-bound scenes of the benchmark it costs 0.1-0.8 of an extra lit
    /// pass, the back-face lines 2.5-3.
    Edges,
}

impl OutlineMethod {
    /// Every method's setting name.
    pub const NAMES: &'static [&'static str] = &["lines", "hull", "screen", "edges"];

    fn parse(s: &str) -> Option<OutlineMethod> {
        match s {
            "lines" => Some(OutlineMethod::Lines),
            "hull" => Some(OutlineMethod::Hull),
            "screen" => Some(OutlineMethod::Screen),
            "edges" => Some(OutlineMethod::Edges),
            _ => None,
        }
    }
}

/// How the band is evaluated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Per-vertex signed L.n as a 1D texture coordinate (the seed's runtime step).
    Vertex,
    /// The band decided per pixel by a GLSL program from the interpolated normal.
    Pixel,
    /// Immediate mode split along the band boundaries on the CPU (Claes et al.), pieces
    /// filled with flat band colours; lists and arrays as in `Vertex`.
    Split,
    /// Per draw, the cheapest mode that meets the accuracy of `Vertex`: `Split` for
    /// immediate mode where it applies, else `Vertex`.
    Auto,
    /// Band boundaries that follow the smooth surface the vertex normals describe
    /// (`crate::smooth`): immediate-mode triangles refined on the CPU where their normals
    /// diverge, then split as in `Split`; lists and arrays as in `Pixel`.
    Smooth,
    /// Pass every call through untouched (celgl loaded but inactive).
    Off,
}

impl Mode {
    /// Every mode's setting name.
    pub const NAMES: &'static [&'static str] = &["auto", "vertex", "pixel", "split", "off", "smooth"];

    fn parse(s: &str) -> Option<Mode> {
        match s {
            "vertex" => Some(Mode::Vertex),
            "pixel" => Some(Mode::Pixel),
            "split" => Some(Mode::Split),
            "auto" => Some(Mode::Auto),
            "smooth" => Some(Mode::Smooth),
            "off" => Some(Mode::Off),
            _ => None,
        }
    }
}

/// Where log lines go.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LogTarget {
    /// Silent (the default).
    Off,
    /// Standard error of the host program.
    Stderr,
    /// Appended to this file (only written when the setting names it).
    File(String),
}

/// All of celgl's settings.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// Ramp style.
    pub style: Style,
    /// L.n at which the shadow band ends and the lit band starts.
    pub threshold: f32,
    /// `bands=N`: N equal bands between C_s and C_i (weights 0, 1/(N-1), ..., 1), in place
    /// of the style's.
    pub bands: Option<u32>,
    /// `thresholds=a:b:...`: where each band starts (one less than the bands), in place of
    /// the style's or `bands`' own boundaries.
    pub thresholds: Option<Vec<f32>>,
    /// `highlight=K`: a diffuse highlight band at the lit end, C_s + K (C_i - C_s) (the lit
    /// colour with its diffuse part times K).
    pub highlight: Option<f32>,
    /// Where the highlight band starts, in L.n.
    pub highlight_threshold: f32,
    /// `specular=on`: view-dependent specular highlights, a second ramp over GL's specular
    /// term (N.H)^shininess, hard-edged at `specular_threshold`.
    pub specular: bool,
    /// Where the specular highlight starts, in (N.H)^shininess.
    pub specular_threshold: f32,
    /// `ramp-image=PATH`: a PNG whose first row of texels is the ramp (read by the shim, see
    /// [`Settings::ramp_weights`]).
    pub ramp_image: Option<String>,
    /// The weights of `ramp-image`'s texels ([`crate::ramp::image_weights`]), once read: in
    /// place of the style's bands, texel i of N from L.n = i / N (the seed's 1D map over
    /// max(L.n, 0)).
    pub ramp_weights: Option<Vec<f32>>,
    /// `border=W`: band borders smoothed over W (L.n units on the per-vertex paths, screen
    /// pixels in `mode=pixel`); 0, hard, by default.
    pub border: f32,
    /// `shadow=darker:F`: the shadow colour at least F times the lit colour (so F C_i where the
    /// ambient terms give black), and a lit colour saturated to white taken from the shadow's
    /// hue (see [`crate::tone`]); None (`shadow=off`, the default): the seed's colours.
    pub shadow_darker: Option<f32>,
    /// `rim=W`: a rim light, the band where N.V < W (N the unit normal, V towards the eye),
    /// drawn by the toon program (without GLSL, immediate mode's CPU ramp: a cube map over the
    /// eye-space normal); None (the default): no rim.
    pub rim: Option<f32>,
    /// `rim-color=RRGGBB`: the rim's colour; None: the lit colour brightened halfway to white.
    pub rim_color: Option<[u8; 3]>,
    /// `tints=RRGGBB:...`: one tint per band of the style in force (or `bands=`), each
    /// scaling its band's share of the diffuse light per channel: band k is
    /// C_s + w_k tint_k (C_i - C_s) (see `crate::ramp::Ramp::tint`).
    pub tints: Option<Vec<[u8; 3]>>,
    /// `hatch=on`: pencil-sketch hatching (after Lake et al. 2000): the band's weight picks
    /// how many stroke directions are drawn, over the lit colour as paper (toon program).
    pub hatch: bool,
    /// `hatch-space=object`: strokes in object space (planes through the object, no
    /// shower-door effect); `screen` (the default): in window pixels.
    pub hatch_object: bool,
    /// Evaluation mode.
    pub mode: Mode,
    /// `smooth-angle=DEG` (`mode=smooth`): an edge whose end normals differ by more is
    /// halved (`crate::smooth::Refiner`).
    pub smooth_angle: f32,
    /// Logging.
    pub log: LogTarget,
    /// Shade glCallList(s) (off: lists draw as stock; for comparisons and tests).
    pub lists: bool,
    /// `bind-calls`: the program's lazily bound call sites of calls celgl does not need go
    /// straight to the driver (off: every call passes celgl's exports).
    pub bind_calls: bool,
    /// Shade glDraw* from vertex arrays and buffers (off: as stock).
    pub arrays: bool,
    /// Write the frame at this swap (1 = first) to `capture`.
    pub capture_frame: u32,
    /// PNG file for the captured frame; a report goes beside it (FILE.txt).
    pub capture: Option<String>,
    /// A report of what the program draws with and what celgl did, rewritten at swaps (at
    /// most once a second) to this file (`celgl doctor` reads it).
    pub report: Option<String>,
    /// Test knob: an internal error injected at the Nth vertex of a shaded primitive, to
    /// exercise the fallback (the context then passes everything through).
    pub fault: Option<u64>,
    /// Ink outlines (silhouettes) of lit geometry: the width in screen pixels outside the
    /// silhouette, 0 = none (see `crate::plan::Pass::Ink`).
    pub outline: u32,
    /// The outline's colour, RGB.
    pub outline_color: [u8; 3],
    /// How outlines are drawn.
    pub outline_method: OutlineMethod,
    /// `outline-finish=on`: screen outlines also at glFinish (see [`OutlineMethod::Screen`]).
    pub outline_finish: bool,
    /// `outline-color-edges=on`: screen outlines also where the lit colour changes (band
    /// edges, creases between faces of different bands), not only where the depth jumps.
    pub outline_color_edges: bool,
    /// `crease=DEG`: edges whose faces' normals are more than DEG degrees apart are inked
    /// (`crate::ink::creases`), as lines `outline` pixels wide; None: off.
    pub crease: Option<f32>,
    /// The key combination that switches between stock and cel-shaded while the program runs
    /// (read from the keyboard at swap time); None: no key.
    pub toggle_key: Option<ToggleKey>,
    /// Re-read the settings files when they change (checked at swaps, a few times a second).
    pub reload: bool,
    /// `immediate=program`: under mode=auto, immediate mode takes the toon program per vertex
    /// (`immediate=split`: split on the CPU).
    pub immediate_program: bool,
}

/// A key combination for `toggle-key`: modifiers and one key named as X names it (its keysym
/// name: F12, Home, t, ...). Parsed from `shift+f12`, `ctrl+alt+t`, `F11`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ToggleKey {
    /// Shift held.
    pub shift: bool,
    /// Control held.
    pub ctrl: bool,
    /// Alt (Mod1) held.
    pub alt: bool,
    /// The keysym name, as XStringToKeysym takes it (function keys upper-case: `F12`).
    pub key: String,
}

impl ToggleKey {
    /// Parses `[shift+][ctrl+][alt+]KEY` (case-insensitive modifiers, any order); `off`/`none`
    /// is Ok(None).
    pub fn parse(value: &str) -> Result<Option<ToggleKey>, String> {
        let v = value.trim();
        if matches!(v, "off" | "none" | "") {
            return Ok(None);
        }
        let mut k = ToggleKey { shift: false, ctrl: false, alt: false, key: String::new() };
        let parts: Vec<&str> = v.split('+').map(str::trim).collect();
        let (last, mods) = parts.split_last().expect("split yields at least one piece");
        for m in mods {
            match m.to_ascii_lowercase().as_str() {
                "shift" => k.shift = true,
                "ctrl" | "control" => k.ctrl = true,
                "alt" => k.alt = true,
                other => return Err(format!("unknown modifier '{other}' (valid: shift, ctrl, alt)")),
            }
        }
        if last.is_empty() || !last.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(format!("'{last}' is not a key name"));
        }
        // Function keys are written F1..F35 in X's keysym names; people write f12 too.
        let fkey = last.len() > 1
            && last[..1].eq_ignore_ascii_case("f")
            && last[1..].parse::<u32>().is_ok_and(|n| (1..=35).contains(&n));
        k.key = if fkey { format!("F{}", &last[1..]) } else { last.to_string() };
        Ok(Some(k))
    }
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            style: Style::TwoTone,
            threshold: 0.5,
            bands: None,
            thresholds: None,
            highlight: None,
            highlight_threshold: 0.9,
            specular: false,
            specular_threshold: 0.5,
            border: 0.0,
            shadow_darker: None,
            rim: None,
            rim_color: None,
            tints: None,
            hatch: false,
            hatch_object: false,
            ramp_image: None,
            ramp_weights: None,
            mode: Mode::Auto,
            smooth_angle: crate::smooth::DEFAULT_ANGLE,
            log: LogTarget::Off,
            lists: true,
            bind_calls: true,
            arrays: true,
            capture_frame: 10,
            capture: None,
            report: None,
            fault: None,
            outline: 0,
            outline_color: [0, 0, 0],
            outline_method: OutlineMethod::Edges,
            outline_finish: false,
            outline_color_edges: false,
            crease: None,
            toggle_key: Some(ToggleKey { shift: true, ctrl: false, alt: false, key: "F12".into() }),
            reload: true,
            immediate_program: false,
        }
    }
}

/// The user's celgl config folder: `XDG_CONFIG_HOME/celgl` when that is an absolute path (as
/// the XDG rules require), else `HOME/.config/celgl`; the variables' values are passed in.
pub fn config_dir(
    xdg_config_home: Option<&std::ffi::OsStr>,
    home: Option<&std::ffi::OsStr>,
) -> Option<std::path::PathBuf> {
    let abs = |v: &std::ffi::OsStr| Some(std::path::PathBuf::from(v)).filter(|p| p.is_absolute());
    xdg_config_home.and_then(abs).or_else(|| home.and_then(abs).map(|h| h.join(".config"))).map(|d| d.join("celgl"))
}

/// The name of a program's own settings file, `NAME.conf` in the config folder, from its
/// argv[0]: the last part, when it is a plain file name (not hidden, at most 200 bytes, UTF-8);
/// never `celgl` (`celgl.conf` is the general file).
pub fn program_settings_name(argv0: &std::ffi::OsStr) -> Option<String> {
    let base = std::path::Path::new(argv0).file_name()?.to_str()?;
    let plain = !base.is_empty() && !base.starts_with('.') && base.len() <= 200 && base != "celgl";
    plain.then(|| format!("{base}.conf"))
}

/// One settings file for [`Settings::load_layers`]: what it is (for messages), its name, and
/// its bytes or why it could not be read.
pub struct Layer<'a> {
    /// What kind of file, for messages ("CELGL_CONFIG_FILE", "program settings file").
    pub what: &'a str,
    /// Its path as given.
    pub name: &'a str,
    /// Its bytes, or why it could not be read.
    pub bytes: Result<Vec<u8>, String>,
}

/// One problem found while parsing: printed as a single line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SettingError {
    /// Where: `FILE:LINE` for a settings file line, `CELGL_CONFIG`, or none.
    pub place: Option<String>,
    /// What is wrong, naming the setting and the valid choices.
    pub what: String,
}

impl SettingError {
    /// A problem with no place attached (yet).
    pub fn new(what: impl Into<String>) -> SettingError {
        SettingError { place: None, what: what.into() }
    }

    /// A problem at `place`.
    pub fn at(place: impl Into<String>, what: impl Into<String>) -> SettingError {
        SettingError { place: Some(place.into()), what: what.into() }
    }
}

/// `s` with control characters escaped, so that a message stays one line whatever a setting
/// or a file name contains.
pub fn one_line(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

impl fmt::Display for SettingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("celgl: ")?;
        if let Some(p) = &self.place {
            write!(f, "{}: ", one_line(p))?;
        }
        f.write_str(&one_line(&self.what))
    }
}

/// Settings files larger than this are refused whole: a settings file is a few lines, and a
/// larger one is a mistake (a log, an image, a device) whose contents must not be read.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// At most this many distinct problems are printed, one line each; the rest are counted in
/// one more line (see [`messages`]).
pub const MAX_MESSAGES: usize = 8;

/// The lines to print for `errors`: one per distinct problem (the same message at several
/// places is printed once, at its first place, with how many more there are), at most
/// [`MAX_MESSAGES`] of them, then one line counting the problems not shown.
pub fn messages(errors: &[SettingError]) -> Vec<String> {
    // (index of the first occurrence, further occurrences), in order of first occurrence.
    let mut groups: Vec<(usize, usize)> = Vec::new();
    let mut seen: std::collections::HashMap<&str, usize> = std::collections::HashMap::new();
    for (i, e) in errors.iter().enumerate() {
        match seen.get(e.what.as_str()) {
            Some(&g) => groups[g].1 += 1,
            None => {
                seen.insert(&e.what, groups.len());
                groups.push((i, 0));
            }
        }
    }
    let mut lines: Vec<String> = groups
        .iter()
        .take(MAX_MESSAGES)
        .map(|&(i, more)| match more {
            0 => errors[i].to_string(),
            n => format!("{} (and {n} more like it)", errors[i]),
        })
        .collect();
    let hidden: usize = groups.iter().skip(MAX_MESSAGES).map(|&(_, more)| more + 1).sum();
    if hidden > 0 {
        let kinds = groups.len() - MAX_MESSAGES;
        lines.push(format!("celgl: ... and {hidden} more problems with the settings ({kinds} distinct, not shown)"));
    }
    lines
}

/// Every key, with a one-line description, for messages and `celgl --help`.
pub const KEYS: &[(&str, &str)] = &[
    ("style", "ramp style: two-tone (default), three-tone, dark-comic (lit only where L.n >= 0.75), double-source (lit where |L.n| >= threshold) or gooch (cool to warm by (1 + L.n) / 2, Gooch et al. 1998, in bands=N equal bands, default 4)"),
    ("threshold", "L.n where the lit band starts, -1..1 (default 0.5)"),
    ("bands", "N equal bands from shadow to lit, 2..16, in place of the style's (default: the style's)"),
    ("thresholds", "where each band starts, increasing numbers -1..1 separated by ':', one fewer than the bands (default: the style's)"),
    ("highlight", "off (default) or K, 0..4: a diffuse highlight band C_s + K (C_i - C_s) at the lit end"),
    ("highlight-threshold", "L.n where the highlight band starts, -1..1 (default 0.9)"),
    ("specular", "off (default) or on: hard-edged view-dependent specular highlights from the material's specular and shininess (every path; flat draws: one per face)"),
    ("specular-threshold", "(N.H)^shininess where the specular highlight starts, 0..1 (default 0.5)"),
    ("ramp-image", "a PNG file whose first row (at most 256 texels) is the ramp: each texel's grey level the weight from shadow (black) to lit (white), over L.n from 0 to 1 (default none)"),
    ("shadow", "off (default) or darker:F, F in (0, 1]: the shadow colour at least F times the lit colour (black ambient gives F times lit), a lit colour saturated to white taken from the shadow's hue"),
    ("rim", "off (default) or W, 0..1: a rim light where N.V < W (toon program; immediate mode takes it; without GLSL a cube map on the CPU ramp)"),
    ("rim-color", "the rim light's colour as RRGGBB hex, or lit (default: the lit colour brightened halfway to white)"),
    ("tints", "one RRGGBB tint per band of the style, separated by ':', each scaling its band's share of the diffuse light per channel (default none: white)"),
    ("hatch", "off (default) or on: pencil-sketch hatching, more stroke directions in darker bands, over the lit colour as paper (toon program)"),
    ("hatch-space", "screen (default: strokes in window pixels) or object (strokes fixed to the object)"),
    ("border", "0 (default, hard) or W: band borders smoothed over W, in L.n units (0..1) per vertex, in screen pixels (up to 16) in mode=pixel"),
    ("mode", "auto (default), vertex, pixel, split, smooth (bands follow the smooth surface the normals describe) or off (see the README)"),
    ("smooth-angle", "mode=smooth: the largest angle in degrees between the normals at an edge's two ends before the edge is halved, 0.5..60 (default 4)"),
    ("log", "off (default), stderr, or a file path to append log lines to"),
    ("lists", "on (default) or off: shade display lists (off draws them as stock)"),
    ("bind-calls", "on (default) or off: the program's lazily bound calls that celgl does not need go straight to the driver (off: all pass celgl's exports)"),
    ("arrays", "on (default) or off: shade vertex-array and buffer draws"),
    ("capture", "PNG file to write one frame to, read back at swap time (with FILE.txt, a report)"),
    ("capture_frame", "which swap to capture, 1 = first (default 10)"),
    ("outline", "ink outline width in screen pixels, 0 (default, none) to 16"),
    ("outline-color", "ink outline colour as RRGGBB hex (default 000000, black)"),
    ("outline-method", "edges (default: silhouette edges found on the CPU, drawn as wide lines), lines (back faces drawn again as wide lines), hull (lists and arrays pushed out along normals) or screen (edges of the depth buffer at swap time)"),
    ("outline-finish", "off (default) or on: outline-method=screen also draws at glFinish (OSMesa programs, which have no swap)"),
    ("outline-color-edges", "off (default) or on: outline-method=screen also inks where the lit colour changes (band edges, creases between differently lit faces), on the darker side"),
    ("crease", "off (default) or DEG, 1..179: ink edges whose faces turn by more than DEG degrees (immediate mode, display lists, array draws), outline pixels wide"),
    ("report", "a file to write, at swaps (once a second), what the program draws with and what celgl did"),
    (
        "toggle-key",
        "key switching stock/cel-shaded in a running X program, e.g. ctrl+alt+t, or off (default shift+F12)",
    ),
    ("reload", "on (default) or off: re-read changed settings files while the program runs"),
    ("immediate", "how mode=auto draws immediate mode: split (default: cut into bands on the CPU) or program (the toon program per vertex)"),
    ("fault", "test only: inject an internal error at the Nth shaded vertex (default none)"),
];

fn on_off(key: &str, value: &str) -> Result<bool, SettingError> {
    match value {
        "on" | "1" | "true" | "yes" => Ok(true),
        "off" | "0" | "false" | "no" => Ok(false),
        _ => Err(SettingError::new(format!("invalid value '{value}' for {key} (valid: on, off)"))),
    }
}

/// The widest outline: wider lines than this are not offered by every driver.
pub const MAX_OUTLINE: u32 = 16;

/// `RRGGBB` (an optional leading `#`) as three bytes.
fn parse_rgb(v: &str) -> Option<[u8; 3]> {
    let v = v.strip_prefix('#').unwrap_or(v);
    if v.len() != 6 || !v.bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    let byte = |i: usize| u8::from_str_radix(&v[i..i + 2], 16).ok();
    Some([byte(0)?, byte(2)?, byte(4)?])
}

fn key_names() -> String {
    KEYS.iter().map(|(k, _)| *k).collect::<Vec<_>>().join(", ")
}

impl Settings {
    /// Applies one `key=value` pair, reporting an error for unknown keys or values.
    pub fn apply(&mut self, key: &str, value: &str) -> Result<(), SettingError> {
        let key = key.trim();
        let value = value.trim();
        match key {
            "style" => {
                self.style = Style::parse(value).ok_or_else(|| {
                    SettingError::new(format!("invalid value '{value}' for style (valid: {})", Style::NAMES.join(", ")))
                })?
            }
            "mode" => {
                self.mode = Mode::parse(value).ok_or_else(|| {
                    SettingError::new(format!("invalid value '{value}' for mode (valid: {})", Mode::NAMES.join(", ")))
                })?
            }
            "smooth-angle" | "smooth_angle" => {
                let (lo, hi) = crate::smooth::ANGLE_RANGE;
                match value.parse::<f32>() {
                    Ok(a) if (lo..=hi).contains(&a) => self.smooth_angle = a,
                    _ => {
                        return Err(SettingError::new(format!(
                            "invalid value '{value}' for smooth-angle (valid: degrees from {lo} to {hi})"
                        )))
                    }
                }
            }
            "threshold" => match value.parse::<f32>() {
                Ok(t) if (-1.0..=1.0).contains(&t) => self.threshold = t,
                _ => {
                    return Err(SettingError::new(format!(
                        "invalid value '{value}' for threshold (valid: a number from -1 to 1)"
                    )))
                }
            },
            "bands" => match value.parse::<u32>() {
                Ok(n) if (2..=MAX_BANDS).contains(&n) => self.bands = Some(n),
                _ => {
                    return Err(SettingError::new(format!(
                        "invalid value '{value}' for bands (valid: a whole number from 2 to {MAX_BANDS})"
                    )))
                }
            },
            "thresholds" => match parse_thresholds(value) {
                Some(t) => self.thresholds = Some(t),
                None => {
                    return Err(SettingError::new(format!(
                        "invalid value '{value}' for thresholds (valid: increasing numbers from -1 to 1 separated by ':', one fewer than the bands)"
                    )))
                }
            },
            "highlight" => match value {
                "off" | "0" | "no" | "false" => self.highlight = None,
                _ => match value.parse::<f32>() {
                    Ok(k) if k > 0.0 && k <= 4.0 => self.highlight = Some(k),
                    _ => {
                        return Err(SettingError::new(format!(
                            "invalid value '{value}' for highlight (valid: off, or a factor above 0 up to 4)"
                        )))
                    }
                },
            },
            "highlight-threshold" | "highlight_threshold" => match value.parse::<f32>() {
                Ok(t) if (-1.0..=1.0).contains(&t) => self.highlight_threshold = t,
                _ => {
                    return Err(SettingError::new(format!(
                        "invalid value '{value}' for highlight-threshold (valid: a number from -1 to 1)"
                    )))
                }
            },
            "specular" => self.specular = on_off(key, value)?,
            "ramp-image" | "ramp_image" => self.ramp_image = (!value.is_empty()).then(|| value.to_string()),
            "border" => match value.parse::<f32>() {
                Ok(w) if (0.0..=MAX_BORDER).contains(&w) => self.border = w,
                _ => {
                    return Err(SettingError::new(format!(
                        "invalid value '{value}' for border (valid: 0 for hard borders, or a width up to {MAX_BORDER}: L.n units per vertex, pixels in mode=pixel)"
                    )))
                }
            },
            "shadow" => {
                self.shadow_darker = parse_shadow(value).ok_or_else(|| {
                    SettingError::new(format!(
                        "invalid value '{value}' for shadow (valid: off, or darker:F with F a factor above 0 up to 1, e.g. darker:0.4)"
                    ))
                })?
            }
            "tints" => {
                let t: Option<Vec<[u8; 3]>> = value.split(':').map(|x| parse_rgb(x.trim())).collect();
                self.tints = Some(t.filter(|t| t.len() <= MAX_BANDS as usize).ok_or_else(|| {
                    SettingError::new(format!(
                        "invalid value '{value}' for tints (valid: one RRGGBB per band separated by ':', e.g. ffffff:ffe0c0)"
                    ))
                })?)
            }
            "hatch" => self.hatch = on_off(key, value)?,
            "hatch-space" | "hatch_space" => {
                self.hatch_object = match value {
                    "screen" => false,
                    "object" => true,
                    _ => {
                        return Err(SettingError::new(format!(
                            "invalid value '{value}' for hatch-space (valid: screen, object)"
                        )))
                    }
                }
            }
            "rim" => match value {
                "off" | "0" | "no" | "false" => self.rim = None,
                _ => match value.parse::<f32>() {
                    Ok(w) if w > 0.0 && w <= 1.0 => self.rim = Some(w),
                    _ => {
                        return Err(SettingError::new(format!(
                            "invalid value '{value}' for rim (valid: off, or a width in N.V above 0 up to 1)"
                        )))
                    }
                },
            },
            "rim-color" | "rim_color" => {
                self.rim_color = match value {
                    "lit" => None,
                    _ => Some(parse_rgb(value).ok_or_else(|| {
                        SettingError::new(format!(
                            "invalid value '{value}' for rim-color (valid: six hex digits RRGGBB, e.g. FFFFFF, or lit)"
                        ))
                    })?),
                }
            }
            "specular-threshold" | "specular_threshold" => match value.parse::<f32>() {
                Ok(t) if (0.0..=1.0).contains(&t) => self.specular_threshold = t,
                _ => {
                    return Err(SettingError::new(format!(
                        "invalid value '{value}' for specular-threshold (valid: a number from 0 to 1)"
                    )))
                }
            },
            "log" => {
                self.log = match value {
                    "" | "off" | "0" => LogTarget::Off,
                    "stderr" | "1" | "on" => LogTarget::Stderr,
                    path => LogTarget::File(path.to_string()),
                }
            }
            "lists" => self.lists = on_off(key, value)?,
            "bind-calls" => self.bind_calls = on_off(key, value)?,
            "reload" => self.reload = on_off(key, value)?,
            "immediate" => {
                self.immediate_program = match value {
                    "split" => false,
                    "program" => true,
                    _ => {
                        return Err(SettingError::new(format!(
                            "invalid value '{value}' for immediate (valid: split, program)"
                        )))
                    }
                }
            }
            "toggle-key" => {
                self.toggle_key = ToggleKey::parse(value).map_err(|why| {
                    SettingError::new(format!(
                        "invalid value '{value}' for toggle-key: {why} (valid: [shift+][ctrl+][alt+]KEY, e.g. shift+F12, or off)"
                    ))
                })?
            }
            "arrays" => self.arrays = on_off(key, value)?,
            "fault" => {
                self.fault = Some(value.parse::<u64>().map_err(|_| {
                    SettingError::new(format!("invalid value '{value}' for fault (valid: a whole number)"))
                })?)
            }
            "outline" => match value.parse::<u32>() {
                Ok(n) if n <= MAX_OUTLINE => self.outline = n,
                _ => {
                    return Err(SettingError::new(format!(
                        "invalid value '{value}' for outline (valid: a whole number of pixels from 0 to {MAX_OUTLINE})"
                    )))
                }
            },
            "outline-method" => {
                self.outline_method = OutlineMethod::parse(value).ok_or_else(|| {
                    SettingError::new(format!(
                        "invalid value '{value}' for outline-method (valid: {})",
                        OutlineMethod::NAMES.join(", ")
                    ))
                })?
            }
            "outline-finish" => self.outline_finish = on_off(key, value)?,
            "outline-color-edges" => self.outline_color_edges = on_off(key, value)?,
            "crease" => {
                self.crease = match value {
                    "off" => None,
                    _ => match value.parse::<f32>() {
                        Ok(d) if (1.0..=179.0).contains(&d) => Some(d),
                        _ => {
                            return Err(SettingError::new(format!(
                                "invalid value '{value}' for crease (valid: off, or an angle in degrees from 1 to 179)"
                            )))
                        }
                    },
                }
            }
            "outline-color" | "outline_color" => {
                self.outline_color = parse_rgb(value).ok_or_else(|| {
                    SettingError::new(format!(
                        "invalid value '{value}' for outline-color (valid: six hex digits RRGGBB, e.g. 000000)"
                    ))
                })?
            }
            "capture" => self.capture = (!value.is_empty()).then(|| value.to_string()),
            "report" => self.report = (!value.is_empty()).then(|| value.to_string()),
            "capture_frame" => match value.parse::<u32>() {
                Ok(n) if n >= 1 => self.capture_frame = n,
                _ => {
                    return Err(SettingError::new(format!(
                        "invalid value '{value}' for capture_frame (valid: a whole number from 1)"
                    )))
                }
            },
            _ => return Err(SettingError::new(format!("unknown setting '{key}' (valid: {})", key_names()))),
        }
        Ok(())
    }

    /// Applies a comma-separated list of `key=value` pairs. Empty items are ignored.
    pub fn apply_list(&mut self, list: &str, errors: &mut Vec<SettingError>) {
        for item in list.split(',') {
            self.apply_item(item, errors);
        }
    }

    /// Applies `CELGL_CONFIG` as the environment holds it (bytes): an item that is not UTF-8
    /// is rejected alone, with one message; the others apply.
    pub fn apply_list_bytes(&mut self, list: &[u8], errors: &mut Vec<SettingError>) {
        for item in list.split(|&b| b == b',') {
            match std::str::from_utf8(item) {
                Ok(item) => self.apply_item(item, errors),
                Err(_) => errors.push(SettingError::at(
                    "CELGL_CONFIG",
                    format!("item '{}' is not UTF-8 text; ignored", String::from_utf8_lossy(item).trim()),
                )),
            }
        }
    }

    /// Applies the lines of a settings file: `key=value`, blank lines and `#` comments.
    pub fn apply_file_text(&mut self, name: &str, text: &str, errors: &mut Vec<SettingError>) {
        self.apply_file_bytes(name, text.as_bytes(), errors)
    }

    /// Applies a settings file's bytes: a UTF-8 byte-order mark at the start is skipped (it
    /// would otherwise be an invisible part of the first key); a line that is not UTF-8 text
    /// is rejected alone. Messages are placed at `name:LINE`.
    pub fn apply_file_bytes(&mut self, name: &str, bytes: &[u8], errors: &mut Vec<SettingError>) {
        let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
        let mut lines = bytes.split(|&b| b == b'\n');
        if bytes.ends_with(b"\n") {
            lines.next_back(); // the empty piece after the last newline is not a line
        }
        for (i, line) in lines.enumerate() {
            // '#' is ASCII, so never part of a multi-byte character: a comment may hold any bytes.
            let line = line.split(|&b| b == b'#').next().unwrap_or(b"");
            let before = errors.len();
            match std::str::from_utf8(line) {
                Ok(line) => self.apply_item(line, errors),
                Err(_) => errors.push(SettingError::new("line is not UTF-8 text; ignored")),
            }
            for e in &mut errors[before..] {
                e.place = Some(format!("{name}:{}", i + 1));
            }
        }
    }

    fn apply_item(&mut self, item: &str, errors: &mut Vec<SettingError>) {
        let item = item.trim();
        if item.is_empty() {
            return;
        }
        let (k, v) = match item.split_once('=') {
            Some(kv) => kv,
            None => {
                errors.push(SettingError::new(format!(
                    "setting '{item}' has no '=' (expected key=value; valid keys: {})",
                    key_names()
                )));
                return;
            }
        };
        if let Err(e) = self.apply(k, v) {
            errors.push(e);
        }
    }

    /// Builds the settings the way the shim does: the settings file first (`file`: its name
    /// and its bytes, or why it could not be read), then the `config` list (CELGL_CONFIG's
    /// bytes) on top. Reading the file is the caller's: the shim opens it so that a FIFO or
    /// a device cannot block or flood the host (see `shim/src/config.rs`).
    pub fn load(config: Option<&[u8]>, file: Option<(&str, Result<Vec<u8>, String>)>) -> (Settings, Vec<SettingError>) {
        let layers: Vec<Layer> =
            file.into_iter().map(|(name, bytes)| Layer { what: "CELGL_CONFIG_FILE", name, bytes }).collect();
        Settings::load_layers(config, layers)
    }

    /// Builds the settings from several files, each applied on top of the ones before it (the
    /// shim: the general file in the user's config folder, then the program's own, then
    /// CELGL_CONFIG_FILE), and the `config` list on top of them all.
    pub fn load_layers(config: Option<&[u8]>, files: Vec<Layer<'_>>) -> (Settings, Vec<SettingError>) {
        let mut s = Settings::default();
        let mut errors = Vec::new();
        for f in files {
            match f.bytes {
                Ok(bytes) => s.apply_file_bytes(f.name, &bytes, &mut errors),
                Err(why) => errors.push(SettingError::new(format!("cannot read {} {}: {why}", f.what, f.name))),
            }
        }
        if let Some(list) = config {
            s.apply_list_bytes(list, &mut errors);
        }
        s.check_thresholds(&mut errors);
        s.check_tints(&mut errors);
        (s, errors)
    }

    /// How many bands the ramp has before any highlight: `bands=N`, else the style's.
    pub fn band_count(&self) -> usize {
        self.bands.map_or(self.style.band_count(), |n| n as usize)
    }

    /// `tints=` must give one tint per band; otherwise it is reported (one line) and no band is
    /// tinted.
    pub fn check_tints(&mut self, errors: &mut Vec<SettingError>) {
        let want = self.band_count();
        if let Some(t) = self.tints.as_ref().filter(|t| t.len() != want) {
            let of = match self.bands {
                Some(n) => format!("bands={n}"),
                None => format!("style={}", Style::NAMES[self.style as usize]),
            };
            errors.push(SettingError::new(format!(
                "invalid value for tints: {} given (valid: {want} RRGGBB separated by ':', one per band of {of}); no band is tinted",
                t.len()
            )));
            self.tints = None;
        }
    }

    /// `thresholds=` must give one boundary fewer than the bands; otherwise it is reported
    /// (one line) and the style's own boundaries are kept.
    pub fn check_thresholds(&mut self, errors: &mut Vec<SettingError>) {
        let want = self.band_count() - 1;
        if let Some(t) = self.thresholds.as_ref().filter(|t| t.len() != want) {
            let given = t.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(":");
            let of = match self.bands {
                Some(n) => format!("bands={n}"),
                None => format!("style={}", Style::NAMES[self.style as usize]),
            };
            errors.push(SettingError::new(format!(
                "invalid value '{given}' for thresholds (valid: {want} increasing numbers from -1 to 1 separated by ':', for {of}); the style's own are kept"
            )));
            self.thresholds = None;
        }
    }
}

/// The widest `border=`: 16 pixels in mode=pixel (per vertex, widths past 1 in L.n units
/// blur the whole ramp).
pub const MAX_BORDER: f32 = 16.0;

/// The bands of `style=gooch` unless `bands=` says.
pub const GOOCH_BANDS: usize = 4;

/// `off`, or `darker:F` (`darker` alone: F = 0.5) with F in (0, 1]: Some(None) for off.
fn parse_shadow(value: &str) -> Option<Option<f32>> {
    match value {
        "off" | "none" => Some(None),
        "darker" => Some(Some(0.5)),
        _ => {
            let f = value.strip_prefix("darker:")?.trim().parse::<f32>().ok()?;
            (f > 0.0 && f <= 1.0).then_some(Some(f))
        }
    }
}

/// The most bands `bands=` takes.
pub const MAX_BANDS: u32 = 16;

/// `a:b:...`: finite numbers in -1..1, strictly increasing, at most [`MAX_BANDS`] - 1.
fn parse_thresholds(value: &str) -> Option<Vec<f32>> {
    let t: Vec<f32> = value.split(':').map(|x| x.trim().parse::<f32>().ok()).collect::<Option<_>>()?;
    let ok = !t.is_empty()
        && t.len() < MAX_BANDS as usize
        && t.iter().all(|x| (-1.0..=1.0).contains(x))
        && t.windows(2).all(|w| w[0] < w[1]);
    ok.then_some(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load_list(list: &str) -> (Settings, Vec<SettingError>) {
        Settings::load(Some(list.as_bytes()), None)
    }

    #[test]
    fn toggle_key_parses_modifiers_and_function_keys() {
        let k = |v: &str| ToggleKey::parse(v);
        assert_eq!(
            k("shift+f12").unwrap(),
            Some(ToggleKey { shift: true, ctrl: false, alt: false, key: "F12".into() })
        );
        assert_eq!(k("Ctrl+Alt+t").unwrap(), Some(ToggleKey { shift: false, ctrl: true, alt: true, key: "t".into() }));
        assert_eq!(k("F1").unwrap().unwrap().key, "F1");
        assert_eq!(k("f").unwrap().unwrap().key, "f"); // the letter, not a function key
        assert_eq!(k("off").unwrap(), None);
        assert!(k("hyper+x").is_err());
        assert!(k("shift+").is_err());
        let (s, e) = load_list("toggle-key=meta+q");
        assert_eq!(e.len(), 1);
        let m = e[0].to_string();
        assert!(m.contains("toggle-key") && m.contains("meta") && m.contains("shift+F12"), "{m}");
        assert_eq!(s.toggle_key, Settings::default().toggle_key);
        assert_eq!(load_list("toggle-key=off").0.toggle_key, None);
    }

    #[test]
    fn the_config_folder_and_the_programs_file() {
        use std::ffi::OsStr;
        let d = |x: Option<&str>, h: Option<&str>| config_dir(x.map(OsStr::new), h.map(OsStr::new));
        assert_eq!(d(Some("/x"), Some("/home/u")).unwrap(), std::path::Path::new("/x/celgl"));
        assert_eq!(d(Some("rel"), Some("/home/u")).unwrap(), std::path::Path::new("/home/u/.config/celgl"));
        assert_eq!(d(None, Some("/home/u")).unwrap(), std::path::Path::new("/home/u/.config/celgl"));
        assert_eq!(d(None, None), None);
        let n = |a: &str| program_settings_name(OsStr::new(a));
        assert_eq!(n("/usr/games/glxgears").as_deref(), Some("glxgears.conf"));
        assert_eq!(n("./celgl"), None);
        assert_eq!(n(".hidden"), None);
        assert_eq!(n("/"), None);
    }

    #[test]
    fn layers_apply_in_order_and_the_list_wins() {
        let layer =
            |name: &'static str, text: &str| Layer { what: "settings file", name, bytes: Ok(text.as_bytes().to_vec()) };
        let (s, e) = Settings::load_layers(
            Some(b"mode=vertex"),
            vec![layer("general", "threshold=0.1\nmode=pixel\nstyle=three-tone"), layer("program", "threshold=0.2")],
        );
        assert!(e.is_empty(), "{e:?}");
        assert_eq!((s.threshold, s.mode, s.style), (0.2, Mode::Vertex, Style::ThreeTone));
        let bad = Layer { what: "program settings file", name: "/x/y.conf", bytes: Err("denied".into()) };
        let (_, e) = Settings::load_layers(None, vec![bad]);
        assert_eq!(e[0].to_string(), "celgl: cannot read program settings file /x/y.conf: denied");
    }

    #[test]
    fn defaults() {
        let (s, e) = Settings::load(None, None);
        assert!(e.is_empty());
        assert_eq!(s, Settings::default());
        assert_eq!(s.threshold, 0.5);
        assert_eq!(s.style, Style::TwoTone);
    }

    #[test]
    fn parses_list() {
        let (s, e) = load_list("style=three-tone, threshold=0.25,log=stderr,");
        assert!(e.is_empty(), "{e:?}");
        assert_eq!(s.style, Style::ThreeTone);
        assert_eq!(s.threshold, 0.25);
        assert_eq!(s.log, LogTarget::Stderr);
    }

    #[test]
    fn unknown_key_names_it_and_choices_and_keeps_defaults() {
        let (s, e) = load_list("bogus=1,threshold=0.3");
        assert_eq!(e.len(), 1);
        let msg = e[0].to_string();
        assert!(msg.contains("'bogus'") && msg.contains("style") && msg.contains("threshold"), "{msg}");
        assert!(!msg.contains('\n'));
        assert_eq!(s.threshold, 0.3);
    }

    #[test]
    fn bad_values_keep_default() {
        let (s, e) = load_list("style=plaid,threshold=7,threshold=NaN,mode=warp");
        assert_eq!(e.len(), 4);
        assert!(e[0].to_string().contains("two-tone, three-tone"));
        assert!(e[3].to_string().contains("vertex"));
        assert_eq!(s, Settings::default());
    }

    #[test]
    fn file_then_env_with_line_numbers() {
        let mut s = Settings::default();
        let mut e = Vec::new();
        s.apply_file_text("my.conf", "# comment\nthreshold=0.2\n\nwat\n", &mut e);
        assert_eq!(s.threshold, 0.2);
        assert_eq!(e.len(), 1);
        assert!(e[0].to_string().starts_with("celgl: my.conf:4:"), "{}", e[0]);
        s.apply_list("threshold=0.7", &mut e);
        assert_eq!(s.threshold, 0.7);
    }

    #[test]
    fn every_key_parses_and_rejects_bad_values() {
        let (s, e) = load_list("mode=split,lists=off,arrays=0,capture=/x/y.png,capture_frame=3,fault=7,log=/x/log.txt");
        assert!(e.is_empty(), "{e:?}");
        assert_eq!(s.mode, Mode::Split);
        assert!(!s.lists && !s.arrays);
        assert_eq!(s.capture.as_deref(), Some("/x/y.png"));
        assert_eq!(s.capture_frame, 3);
        assert_eq!(s.fault, Some(7));
        assert_eq!(s.log, LogTarget::File("/x/log.txt".into()));
        assert_eq!(Settings::default().mode, Mode::Auto);
        let (s, e) = load_list("lists=maybe,capture_frame=0,fault=x,mode=auto,=3");
        assert_eq!(e.len(), 4, "{e:?}");
        assert!(e[0].to_string().contains("on, off"));
        assert!(e[1].to_string().contains("capture_frame"));
        assert!(e[2].to_string().contains("fault"));
        assert!(e[3].to_string().contains("unknown setting ''"));
        assert!(s.lists && s.capture_frame == 10 && s.fault.is_none() && s.mode == Mode::Auto);
    }

    #[test]
    fn smooth_mode_and_its_angle() {
        let (s, e) = load_list("mode=smooth,smooth-angle=10");
        assert!(e.is_empty(), "{e:?}");
        assert_eq!((s.mode, s.smooth_angle), (Mode::Smooth, 10.0));
        assert_eq!(Settings::default().smooth_angle, crate::smooth::DEFAULT_ANGLE);
        let (s, e) = load_list("smooth-angle=0.1,smooth-angle=61,smooth-angle=x,smooth-angle=nan,mode=smoothe");
        assert_eq!(e.len(), 5, "{e:?}");
        for m in &e[..4] {
            let m = m.to_string();
            assert!(m.contains("for smooth-angle (valid: degrees from 0.5 to 60)"), "{m}");
        }
        assert!(e[4].to_string().contains("auto, vertex, pixel, split, off, smooth"), "{}", e[4]);
        assert_eq!((s.mode, s.smooth_angle), (Mode::Auto, crate::smooth::DEFAULT_ANGLE));
    }

    #[test]
    fn outline_width_and_colour() {
        let d = Settings::default();
        assert_eq!((d.outline, d.outline_color), (0, [0, 0, 0]), "off and black by default");
        let (s, e) = load_list("outline=3,outline_color=FF8000");
        assert!(e.is_empty(), "{e:?}");
        assert_eq!((s.outline, s.outline_color), (3, [255, 128, 0]));
        let (s, e) = load_list("outline=16,outline-color=#0a0B0c");
        assert!(e.is_empty(), "{e:?}");
        assert_eq!((s.outline, s.outline_color), (16, [10, 11, 12]));
        let (s, e) =
            load_list("outline=17,outline=-1,outline=2.5,outline_color=red,outline_color=12345,outline_color=GG0000");
        assert_eq!(e.len(), 6, "{e:?}");
        for m in &e[..3] {
            let m = m.to_string();
            assert!(m.contains("for outline (valid: a whole number of pixels from 0 to 16)"), "{m}");
        }
        for m in &e[3..] {
            let m = m.to_string();
            assert!(m.contains("for outline-color (valid: six hex digits RRGGBB"), "{m}");
        }
        assert!(e.iter().all(|m| !m.to_string().contains('\n')));
        assert_eq!((s.outline, s.outline_color), (0, [0, 0, 0]), "bad values keep the defaults");
        let (s, e) = load_list("outline-method=hull");
        assert!(e.is_empty() && s.outline_method == OutlineMethod::Hull, "{e:?}");
        let (s, e) = load_list("outline-method=fur");
        assert!(e[0].to_string().contains("for outline-method (valid: lines, hull, screen, edges)"), "{e:?}");
        assert_eq!(s.outline_method, OutlineMethod::Edges, "edges by default");
        assert!(!s.outline_finish, "outline-finish off by default");
        let (s, e) = load_list("outline-method=screen,outline-finish=on");
        assert!(e.is_empty() && s.outline_method == OutlineMethod::Screen && s.outline_finish, "{e:?}");
        let (_, e) = load_list("outline-finish=sometimes");
        assert!(e[0].to_string().contains("for outline-finish (valid: on, off)"), "{e:?}");
        assert!(!Settings::default().outline_color_edges, "colour edges off by default");
        let (s, e) = load_list("outline-color-edges=on");
        assert!(e.is_empty() && s.outline_color_edges, "{e:?}");
        let (_, e) = load_list("outline-color-edges=1/8");
        assert!(e[0].to_string().contains("for outline-color-edges (valid: on, off)"), "{e:?}");
        assert_eq!(Settings::default().crease, None, "creases off by default");
        let (s, e) = load_list("crease=60");
        assert!(e.is_empty() && s.crease == Some(60.0), "{e:?}");
        let (s, e) = load_list("crease=30,crease=off");
        assert!(e.is_empty() && s.crease.is_none(), "{e:?}");
        let (s, e) = load_list("crease=0,crease=180,crease=sharp");
        assert_eq!(e.len(), 3);
        assert!(e
            .iter()
            .all(|m| m.to_string().contains("for crease (valid: off, or an angle in degrees from 1 to 179)")));
        assert!(s.crease.is_none());
    }

    #[test]
    fn missing_file_is_reported_not_fatal() {
        let file = ("/nonexistent/celgl.conf", Err("No such file or directory".to_string()));
        let (s, e) = Settings::load(Some(b"threshold=0.4"), Some(file));
        assert_eq!(e.len(), 1);
        assert!(e[0].to_string().contains("/nonexistent/celgl.conf"), "{}", e[0]);
        assert_eq!(s.threshold, 0.4);
    }

    #[test]
    fn non_utf8_item_is_rejected_alone() {
        let (s, e) = Settings::load(Some(b"threshold=0.3,style=\xff\xfe,mode=split"), None);
        assert_eq!(e.len(), 1, "{e:?}");
        let msg = e[0].to_string();
        assert!(msg.starts_with("celgl: CELGL_CONFIG: item 'style=") && msg.contains("UTF-8"), "{msg}");
        assert_eq!((s.threshold, s.mode, s.style), (0.3, Mode::Split, Style::TwoTone));
        let mut s = Settings::default();
        let mut e = Vec::new();
        s.apply_file_bytes("f", b"threshold=0.2\nstyle=\xc3\n# caf\xe9\nmode=pixel # \xff\n", &mut e);
        assert_eq!(e.len(), 1, "{e:?}");
        assert!(e[0].to_string().starts_with("celgl: f:2: line is not UTF-8"), "{}", e[0]);
        assert_eq!((s.threshold, s.mode), (0.2, Mode::Pixel));
    }

    #[test]
    fn byte_order_mark_is_skipped() {
        let mut s = Settings::default();
        let mut e = Vec::new();
        s.apply_file_text("f", "\u{feff}threshold=0.2\r\nmode=split\r\n", &mut e);
        assert!(e.is_empty(), "{e:?}");
        assert_eq!((s.threshold, s.mode), (0.2, Mode::Split));
        // Only at the start: elsewhere it is part of a key, and named.
        s.apply_file_text("f", "mode=auto\n\u{feff}style=three-tone\n", &mut e);
        assert_eq!(e.len(), 1);
    }

    #[test]
    fn messages_are_one_line_each_and_capped() {
        let (_, e) = load_list("a\nb=1,style=x\ty");
        let lines = messages(&e);
        assert_eq!(lines.len(), 2);
        assert!(lines.iter().all(|l| !l.contains('\n') && !l.contains('\t')), "{lines:?}");
        assert!(lines[0].contains("a\\nb"), "{}", lines[0]);
        // The same problem on many lines: once, with a count.
        let mut s = Settings::default();
        let mut e = Vec::new();
        s.apply_file_text("f", &"style=plaid\n".repeat(1000), &mut e);
        let lines = messages(&e);
        assert_eq!(
            lines,
            ["celgl: f:1: invalid value 'plaid' for style (valid: two-tone, three-tone, dark-comic, double-source, gooch) (and 999 more like it)"]
        );
        // Many distinct problems: MAX_MESSAGES lines, then a count of the rest.
        let list: String = (0..100).map(|i| format!("k{i}=1,")).collect();
        let (_, e) = load_list(&list);
        let lines = messages(&e);
        assert_eq!(lines.len(), MAX_MESSAGES + 1);
        assert!(lines[MAX_MESSAGES].contains(&format!("{} more problems", 100 - MAX_MESSAGES)), "{lines:?}");
        assert!(messages(&[]).is_empty());
    }

    #[test]
    fn tone_keys_parse_and_bad_values_keep_defaults() {
        let (s, e) =
            load_list("style=dark-comic,bands=5,thresholds=-0.5:0:0.5:0.9,highlight=1.3,highlight-threshold=0.95");
        assert!(e.is_empty(), "{e:?}");
        assert_eq!(s.style, Style::DarkComic);
        assert_eq!(s.bands, Some(5));
        assert_eq!(s.thresholds, Some(vec![-0.5, 0.0, 0.5, 0.9]));
        assert_eq!((s.highlight, s.highlight_threshold), (Some(1.3), 0.95));
        let (s, e) = load_list("style=double-source,highlight=off,highlight_threshold=0.8");
        assert!(e.is_empty(), "{e:?}");
        assert_eq!((s.style, s.highlight, s.highlight_threshold), (Style::DoubleSource, None, 0.8));
        let (s, e) = load_list("bands=1,bands=x,thresholds=0.5:0.2,thresholds=a,highlight=9,highlight-threshold=2");
        assert_eq!(e.len(), 6, "{e:?}");
        for (m, key, valid) in [
            (0, "bands", "2 to 16"),
            (1, "bands", "2 to 16"),
            (2, "thresholds", "increasing"),
            (3, "thresholds", "':'"),
            (4, "highlight", "off"),
            (5, "highlight-threshold", "-1 to 1"),
        ] {
            let msg = e[m].to_string();
            assert!(msg.contains(key) && msg.contains(valid) && !msg.contains('\n'), "{msg}");
        }
        assert_eq!(s, Settings::default());
        let (s, e) = load_list("specular=on,specular-threshold=0.8");
        assert!(e.is_empty(), "{e:?}");
        assert!(s.specular && s.specular_threshold == 0.8);
        let (s, e) = load_list("border=0.1");
        assert!(e.is_empty() && s.border == 0.1, "{e:?}");
        let (s, e) = load_list("border=-1,border=wide,border=17");
        assert_eq!(e.len(), 3, "{e:?}");
        assert!(e.iter().all(|e| e.to_string().contains("for border (valid: 0 for hard borders")), "{e:?}");
        assert_eq!(s, Settings::default());
        let (s, e) = load_list("specular=shiny,specular-threshold=1.5");
        assert_eq!(e.len(), 2, "{e:?}");
        assert!(e[0].to_string().contains("specular") && e[0].to_string().contains("on, off"));
        assert!(e[1].to_string().contains("specular-threshold") && e[1].to_string().contains("0 to 1"));
        assert_eq!(s, Settings::default());
    }

    #[test]
    fn tone_map_and_rim_keys_parse_and_bad_values_keep_defaults() {
        let (s, e) = load_list("shadow=darker:0.4,style=gooch,rim=0.3,rim-color=ff0080");
        assert!(e.is_empty(), "{e:?}");
        assert_eq!(
            (s.shadow_darker, s.style, s.rim, s.rim_color),
            (Some(0.4), Style::Gooch, Some(0.3), Some([255, 0, 128]))
        );
        assert_eq!(s.band_count(), GOOCH_BANDS);
        let (s, e) = load_list("shadow=darker,rim-color=lit,rim=off");
        assert!(e.is_empty() && s.shadow_darker == Some(0.5) && s.rim.is_none() && s.rim_color.is_none(), "{e:?}");
        let (s, e) = load_list("shadow=darker:0,shadow=darker:1.5,shadow=lighter,rim=2,rim=x,rim-color=red");
        assert_eq!(e.len(), 6, "{e:?}");
        for (m, key, valid) in [(0, "shadow", "darker:F"), (3, "rim", "off, or a width"), (5, "rim-color", "RRGGBB")] {
            let msg = e[m].to_string();
            assert!(msg.contains(key) && msg.contains(valid) && !msg.contains('\n'), "{msg}");
        }
        assert_eq!(s, Settings::default());
        assert!(load_list("style=plaid").1[0].to_string().contains("gooch"));
    }

    #[test]
    fn hatch_keys_parse() {
        let (s, e) = load_list("hatch=on,hatch-space=object");
        assert!(e.is_empty() && s.hatch && s.hatch_object, "{e:?}");
        let (s, e) = load_list("hatch=pencil,hatch-space=paper");
        assert_eq!(e.len(), 2, "{e:?}");
        assert!(e[0].to_string().contains("hatch (valid: on, off)"));
        assert!(e[1].to_string().contains("hatch-space (valid: screen, object)"));
        assert_eq!(s, Settings::default());
    }

    #[test]
    fn tints_are_one_per_band() {
        let (s, e) = load_list("tints=ffffff:ff8000:#000010,style=three-tone");
        assert!(e.is_empty(), "{e:?}");
        assert_eq!(s.tints, Some(vec![[255, 255, 255], [255, 128, 0], [0, 0, 16]]));
        let (s, e) = load_list("tints=ffffff:ff8000:000010");
        assert!(e.len() == 1 && s.tints.is_none(), "{e:?}");
        let m = e[0].to_string();
        assert!(
            m.contains("tints") && m.contains("3 given") && m.contains("2 RRGGBB") && m.contains("style=two-tone"),
            "{m}"
        );
        let (_, e) = load_list("tints=red,bands=4,tints=ffffff:ffffff");
        assert_eq!(e.len(), 2, "{e:?}");
        assert!(
            e[0].to_string().contains("for tints (valid: one RRGGBB per band") && e[1].to_string().contains("bands=4")
        );
    }

    #[test]
    fn thresholds_must_match_the_band_count() {
        let (s, e) = load_list("thresholds=0.2:0.6");
        assert_eq!(e.len(), 1, "{e:?}");
        let msg = e[0].to_string();
        assert!(msg.contains("thresholds") && msg.contains("1 increasing") && msg.contains("style=two-tone"), "{msg}");
        assert_eq!(s, Settings::default());
        let (s, e) = load_list("thresholds=0.2:0.6,style=three-tone");
        assert!(e.is_empty(), "the count is checked after every setting: {e:?}");
        assert_eq!(s.thresholds, Some(vec![0.2, 0.6]));
        let (_, e) = load_list("bands=4,thresholds=0.2:0.6");
        assert!(e.len() == 1 && e[0].to_string().contains("for bands=4"), "{e:?}");
    }
}
