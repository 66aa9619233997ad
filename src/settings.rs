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
}

impl Style {
    /// Every style's setting name, for messages and `--help`.
    pub const NAMES: &'static [&'static str] = &["two-tone", "three-tone"];

    fn parse(s: &str) -> Option<Style> {
        match s {
            "two-tone" => Some(Style::TwoTone),
            "three-tone" => Some(Style::ThreeTone),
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
    /// Pass every call through untouched (celgl loaded but inactive).
    Off,
}

impl Mode {
    /// Every mode's setting name.
    pub const NAMES: &'static [&'static str] = &["auto", "vertex", "pixel", "split", "off"];

    fn parse(s: &str) -> Option<Mode> {
        match s {
            "vertex" => Some(Mode::Vertex),
            "pixel" => Some(Mode::Pixel),
            "split" => Some(Mode::Split),
            "auto" => Some(Mode::Auto),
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
    /// Evaluation mode.
    pub mode: Mode,
    /// Logging.
    pub log: LogTarget,
    /// Shade glCallList(s) (off: lists draw as stock; for comparisons and tests).
    pub lists: bool,
    /// Shade glDraw* from vertex arrays and buffers (off: as stock).
    pub arrays: bool,
    /// Write the frame at this swap (1 = first) to `capture`.
    pub capture_frame: u32,
    /// PNG file for the captured frame; a report goes beside it (FILE.txt).
    pub capture: Option<String>,
    /// Test knob: an internal error injected at the Nth vertex of a shaded primitive, to
    /// exercise the fallback (the context then passes everything through).
    pub fault: Option<u64>,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            style: Style::TwoTone,
            threshold: 0.5,
            mode: Mode::Auto,
            log: LogTarget::Off,
            lists: true,
            arrays: true,
            capture_frame: 10,
            capture: None,
            fault: None,
        }
    }
}

/// One problem found while parsing: printed as a single line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SettingError(pub String);

impl fmt::Display for SettingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "celgl: {}", self.0)
    }
}

/// Every key, with a one-line description, for messages and `celgl --help`.
pub const KEYS: &[(&str, &str)] = &[
    ("style", "ramp style: two-tone (default) or three-tone"),
    ("threshold", "L.n where the lit band starts, -1..1 (default 0.5)"),
    ("mode", "auto (default), vertex, pixel, split or off (see the README)"),
    ("log", "off (default), stderr, or a file path to append log lines to"),
    ("lists", "on (default) or off: shade display lists (off draws them as stock)"),
    ("arrays", "on (default) or off: shade vertex-array and buffer draws"),
    ("capture", "PNG file to write one frame to, read back at swap time (with FILE.txt, a report)"),
    ("capture_frame", "which swap to capture, 1 = first (default 10)"),
    ("fault", "test only: inject an internal error at the Nth shaded vertex (default none)"),
];

fn on_off(key: &str, value: &str) -> Result<bool, SettingError> {
    match value {
        "on" | "1" | "true" | "yes" => Ok(true),
        "off" | "0" | "false" | "no" => Ok(false),
        _ => Err(SettingError(format!("invalid value '{value}' for {key} (valid: on, off)"))),
    }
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
                    SettingError(format!("invalid value '{value}' for style (valid: {})", Style::NAMES.join(", ")))
                })?
            }
            "mode" => {
                self.mode = Mode::parse(value).ok_or_else(|| {
                    SettingError(format!("invalid value '{value}' for mode (valid: {})", Mode::NAMES.join(", ")))
                })?
            }
            "threshold" => match value.parse::<f32>() {
                Ok(t) if (-1.0..=1.0).contains(&t) => self.threshold = t,
                _ => {
                    return Err(SettingError(format!(
                        "invalid value '{value}' for threshold (valid: a number from -1 to 1)"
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
            "arrays" => self.arrays = on_off(key, value)?,
            "fault" => {
                self.fault =
                    Some(value.parse::<u64>().map_err(|_| {
                        SettingError(format!("invalid value '{value}' for fault (valid: a whole number)"))
                    })?)
            }
            "capture" => self.capture = (!value.is_empty()).then(|| value.to_string()),
            "capture_frame" => match value.parse::<u32>() {
                Ok(n) if n >= 1 => self.capture_frame = n,
                _ => {
                    return Err(SettingError(format!(
                        "invalid value '{value}' for capture_frame (valid: a whole number from 1)"
                    )))
                }
            },
            _ => return Err(SettingError(format!("unknown setting '{key}' (valid: {})", key_names()))),
        }
        Ok(())
    }

    /// Applies a comma-separated list of `key=value` pairs. Empty items are ignored.
    pub fn apply_list(&mut self, list: &str, errors: &mut Vec<SettingError>) {
        for item in list.split(',') {
            self.apply_item(item, errors);
        }
    }

    /// Applies the lines of a settings file: `key=value`, blank lines and `#` comments.
    pub fn apply_file_text(&mut self, name: &str, text: &str, errors: &mut Vec<SettingError>) {
        for (i, line) in text.lines().enumerate() {
            let line = line.split('#').next().unwrap_or("");
            let before = errors.len();
            self.apply_item(line, errors);
            for e in &mut errors[before..] {
                e.0 = format!("{name}:{}: {}", i + 1, e.0);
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
                errors.push(SettingError(format!(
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

    /// Reads the settings the way the shim does: the file named by `config_file` (if any),
    /// then the `config` list on top.
    pub fn load(config: Option<&str>, config_file: Option<&str>) -> (Settings, Vec<SettingError>) {
        let mut s = Settings::default();
        let mut errors = Vec::new();
        if let Some(path) = config_file.filter(|p| !p.is_empty()) {
            match std::fs::read_to_string(path) {
                Ok(text) => s.apply_file_text(path, &text, &mut errors),
                Err(e) => errors.push(SettingError(format!("cannot read CELGL_CONFIG_FILE {path}: {e}"))),
            }
        }
        if let Some(list) = config {
            s.apply_list(list, &mut errors);
        }
        (s, errors)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let (s, e) = Settings::load(Some("style=three-tone, threshold=0.25,log=stderr,"), None);
        assert!(e.is_empty(), "{e:?}");
        assert_eq!(s.style, Style::ThreeTone);
        assert_eq!(s.threshold, 0.25);
        assert_eq!(s.log, LogTarget::Stderr);
    }

    #[test]
    fn unknown_key_names_it_and_choices_and_keeps_defaults() {
        let (s, e) = Settings::load(Some("bogus=1,threshold=0.3"), None);
        assert_eq!(e.len(), 1);
        let msg = e[0].to_string();
        assert!(msg.contains("'bogus'") && msg.contains("style") && msg.contains("threshold"), "{msg}");
        assert!(!msg.contains('\n'));
        assert_eq!(s.threshold, 0.3);
    }

    #[test]
    fn bad_values_keep_default() {
        let (s, e) = Settings::load(Some("style=plaid,threshold=7,threshold=NaN,mode=warp"), None);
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
        let (s, e) = Settings::load(
            Some("mode=split,lists=off,arrays=0,capture=/x/y.png,capture_frame=3,fault=7,log=/x/log.txt"),
            None,
        );
        assert!(e.is_empty(), "{e:?}");
        assert_eq!(s.mode, Mode::Split);
        assert!(!s.lists && !s.arrays);
        assert_eq!(s.capture.as_deref(), Some("/x/y.png"));
        assert_eq!(s.capture_frame, 3);
        assert_eq!(s.fault, Some(7));
        assert_eq!(s.log, LogTarget::File("/x/log.txt".into()));
        assert_eq!(Settings::default().mode, Mode::Auto);
        let (s, e) = Settings::load(Some("lists=maybe,capture_frame=0,fault=x,mode=auto,=3"), None);
        assert_eq!(e.len(), 4, "{e:?}");
        assert!(e[0].to_string().contains("on, off"));
        assert!(e[1].to_string().contains("capture_frame"));
        assert!(e[2].to_string().contains("fault"));
        assert!(e[3].to_string().contains("unknown setting ''"));
        assert!(s.lists && s.capture_frame == 10 && s.fault.is_none() && s.mode == Mode::Auto);
    }

    #[test]
    fn missing_file_is_reported_not_fatal() {
        let (s, e) = Settings::load(Some("threshold=0.4"), Some("/nonexistent/celgl.conf"));
        assert_eq!(e.len(), 1);
        assert_eq!(s.threshold, 0.4);
    }
}
