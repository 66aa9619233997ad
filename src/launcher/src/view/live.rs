//! The settings the viewer's keys switch, and the settings file they are written to (the
//! shim reads it again at a swap when it changed). Which switches there are follows the
//! settings the core knows (`celgl::settings::KEYS`): a shim with outlines gets an outline key.

use celgl::settings::{Mode, Style, KEYS};
use std::path::PathBuf;

/// One setting a key steps through: its values in order (None: the line left out, so the
/// shim's default applies).
pub struct Switch {
    pub key: &'static str,
    pub setting: &'static str,
    pub values: Vec<Option<&'static str>>,
    pub at: usize,
}

impl Switch {
    fn value(&self) -> Option<&'static str> {
        self.values[self.at]
    }
}

fn known(setting: &str) -> bool {
    KEYS.iter().any(|(k, _)| *k == setting)
}

/// Every switch this build's settings have: style (s), mode (m), and where the core knows
/// them, outline (o), bands (b), highlight (h).
fn switches() -> Vec<Switch> {
    let mut v = vec![
        Switch { key: "s", setting: "style", values: Style::NAMES.iter().map(|s| Some(*s)).collect(), at: 0 },
        Switch { key: "m", setting: "mode", values: Mode::NAMES.iter().map(|s| Some(*s)).collect(), at: 0 },
    ];
    let optional: [(&str, &str, &[Option<&str>]); 3] = [
        ("o", "outline", &[Some("0"), Some("2"), Some("4")]),
        ("b", "bands", &[None, Some("3"), Some("4"), Some("6")]),
        ("h", "highlight", &[Some("off"), Some("1"), Some("2")]),
    ];
    for (key, setting, values) in optional {
        if known(setting) {
            v.push(Switch { key, setting, values: values.to_vec(), at: 0 });
        }
    }
    v
}

/// The settings names the viewer manages (written to its file, never to CELGL_CONFIG, which
/// the shim applies last and which would pin them).
pub fn managed() -> Vec<&'static str> {
    switches().iter().map(|s| s.setting).chain(["threshold"]).collect()
}

pub struct Live {
    file: Option<PathBuf>,
    /// The file's lines that are not the viewer's (the user's own settings file, copied).
    base: String,
    pub switches: Vec<Switch>,
    pub threshold: f32,
}

impl Live {
    /// The state as the file (written by `celgl view`) sets it: the last line for each wins.
    pub fn read(file: Option<PathBuf>) -> Live {
        let text = file.as_ref().and_then(|f| std::fs::read_to_string(f).ok()).unwrap_or_default();
        let mut live = Live { file, base: String::new(), switches: switches(), threshold: 0.5 };
        for line in text.lines() {
            let item = line.split_once('=').map(|(k, v)| (k.trim(), v.trim()));
            let Some((k, v)) = item.filter(|(k, _)| managed().contains(k)) else {
                if !line.starts_with("# celgl view") {
                    live.base.push_str(line);
                    live.base.push('\n');
                }
                continue;
            };
            if k == "threshold" {
                live.threshold = v.parse().unwrap_or(live.threshold);
            } else if let Some(s) = live.switches.iter_mut().find(|s| s.setting == k) {
                s.at = s.values.iter().position(|x| *x == Some(v)).unwrap_or(s.at);
            }
        }
        live
    }

    pub fn text(&self) -> String {
        let mut s = format!("{}# celgl view: the settings its keys switch\n", self.base);
        for sw in &self.switches {
            if let Some(v) = sw.value() {
                s.push_str(&format!("{}={v}\n", sw.setting));
            }
        }
        s.push_str(&format!("threshold={:.2}\n", self.threshold));
        s
    }

    /// A key: steps its switch (or the threshold, for "up"/"down"); true when it changed one.
    pub fn press(&mut self, key: &str) -> bool {
        if key == "up" || key == "down" {
            let d = if key == "up" { 5.0 } else { -5.0 };
            self.threshold = ((self.threshold * 100.0).round() + d).clamp(-100.0, 100.0) / 100.0;
            return true;
        }
        match self.switches.iter_mut().find(|s| s.key == key) {
            Some(s) => {
                s.at = (s.at + 1) % s.values.len();
                true
            }
            None => false,
        }
    }

    /// Rewrites the file whole, through a temporary file and a rename, so the shim never reads
    /// half of it (and sees a new file: another inode).
    pub fn write(&self) {
        let Some(f) = &self.file else { return };
        let tmp = f.with_extension("tmp");
        if let Err(e) = std::fs::write(&tmp, self.text()).and_then(|_| std::fs::rename(&tmp, f)) {
            eprintln!("celgl view: cannot write {}: {e}", f.display());
        }
    }

    pub fn summary(&self) -> String {
        let mut parts: Vec<String> =
            self.switches.iter().map(|s| format!("{} {}", s.setting, s.value().unwrap_or("default"))).collect();
        parts.insert(1.min(parts.len()), format!("threshold {:.2}", self.threshold));
        parts.join(" · ")
    }

    /// The keys, for the help line and the title.
    pub fn legend(&self) -> String {
        let mut s: Vec<String> = self.switches.iter().map(|s| format!("{} {}", s.key, s.setting)).collect();
        s.push("Up/Down threshold".into());
        s.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_step_the_settings_and_the_file_keeps_the_users_lines() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("s.conf");
        std::fs::write(
            &f,
            "# from the user\nlog=stderr\n# celgl view: the settings its keys switch\nmode=pixel\nthreshold=0.3\n",
        )
        .unwrap();
        let mut live = Live::read(Some(f.clone()));
        assert_eq!(live.threshold, 0.3);
        assert!(live.press("m"), "m steps the mode");
        assert!(live.press("down"));
        assert!(!live.press("z"));
        live.write();
        let text = std::fs::read_to_string(&f).unwrap();
        assert!(text.starts_with("# from the user\nlog=stderr\n"), "{text}");
        // pixel is followed by split in Mode::NAMES.
        assert!(text.contains("mode=split\n") && text.contains("threshold=0.25\n"), "{text}");
        assert_eq!(text.matches("# celgl view").count(), 1, "{text}");
        // Read back: the same state.
        let again = Live::read(Some(f));
        assert_eq!(again.text(), text);
        // Every value written is one the settings parser takes.
        for sw in switches() {
            for v in sw.values.iter().flatten() {
                let mut errors = Vec::new();
                celgl::settings::Settings::default().apply_list(&format!("{}={v}", sw.setting), &mut errors);
                assert!(errors.is_empty(), "{}={v}: {:?}", sw.setting, errors.first().map(|e| &e.what));
            }
        }
    }
}
