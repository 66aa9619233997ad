//! What a program draws with, counted per context at each draw (`report=FILE`, and `celgl
//! doctor`): draws by kind, lit or not, and the features the lit ones use. Counting is a few
//! compares and additions per draw (never per vertex), done on the context's own counters.

use celgl::gl as e;
use celgl::plan::DrawKind;
use celgl::state::GlState;
use std::fmt::Write;

/// One context's counts (summed over contexts for the report).
#[derive(Clone, Debug, Default)]
pub struct Census {
    /// glBegin/glEnd primitives: all, lit.
    pub immediate: [u64; 2],
    /// glCallList(s) runs: all, lit.
    pub lists: [u64; 2],
    /// glDraw* (client arrays or buffer objects): all, lit.
    pub arrays: [u64; 2],
    /// Lit draws with: texturing, blending, fog, colour material, two-sided lighting, flat
    /// shading, the program's own GLSL program, polygons as lines or points.
    pub textured: u64,
    pub blended: u64,
    pub fogged: u64,
    pub color_material: u64,
    pub two_sided: u64,
    pub flat: u64,
    pub own_program: u64,
    pub wireframe: u64,
    /// The most lights on in one lit draw.
    pub max_lights: u32,
    /// What the last draw added (`Census::note_again`).
    last: Noted,
    /// Draws like `last` not yet in the counts (the glBegin lane's: added at the next noted
    /// draw or when the counts are summed, `Census::add`), so counting a run of them costs an
    /// addition.
    pending: u64,
}

/// What one draw adds to the counts.
#[derive(Clone, Copy, Debug, Default)]
struct Noted {
    /// The kind's counters (0: immediate, 1: lists, 2: arrays); None: nothing (compiled).
    slot: Option<u8>,
    lit: bool,
    /// textured, blended, fogged, colour material, two-sided, flat, own program, wireframe.
    features: [bool; 8],
}

impl Census {
    /// Counts one draw.
    pub fn note(&mut self, st: &GlState, kind: &DrawKind) {
        self.settle();
        self.last = if st.compiling_only() {
            Noted::default() // compiled into a list, not drawn
        } else {
            let units = &st.units[..st.units_touched];
            Noted {
                slot: Some(match kind {
                    DrawKind::Immediate(_) => 0,
                    DrawKind::List { .. } => 1,
                    DrawKind::Arrays => 2,
                }),
                lit: st.lighting.enabled,
                features: [
                    units.iter().any(|u| u.any()),
                    st.blend,
                    st.fog,
                    st.lighting.color_material,
                    st.lighting.model.two_side,
                    st.shade_model == e::FLAT,
                    st.program != 0,
                    st.polygon_mode.iter().any(|&m| m != e::FILL),
                ],
            }
        };
        if self.last.lit {
            let on = st.lighting.lights.iter().filter(|l| l.enabled).count() as u32;
            self.max_lights = self.max_lights.max(on);
        }
        self.add_noted(self.last, 1);
    }

    /// Counts an immediate-mode primitive whose state the caller knows to be the last noted
    /// draw's, where that was one too (`Draw::begin`'s fast lane: nothing the counts look at
    /// changed since); otherwise as `note`.
    #[inline]
    pub fn note_immediate_again(&mut self, st: &GlState, mode: u32) {
        if self.last.slot == Some(0) {
            self.note_again();
        } else {
            self.note(st, &DrawKind::Immediate(mode));
        }
    }

    /// Whether the last noted draw was an immediate-mode primitive (what
    /// [`Census::note_immediate_repeats`] counts again).
    pub fn last_immediate(&self) -> bool {
        self.last.slot == Some(0)
    }

    /// Counts `times` more immediate-mode primitives like the last noted one, which was one
    /// (the glBegin lane's, `Draw::lane_fold`); nothing otherwise.
    pub fn note_immediate_repeats(&mut self, times: u64) {
        if self.last_immediate() {
            self.pending = self.pending.wrapping_add(times);
        }
    }

    /// Counts one more draw like the last one noted.
    #[inline]
    fn note_again(&mut self) {
        self.pending = self.pending.wrapping_add(1);
    }

    /// Adds the pending draws to the counts.
    #[inline]
    fn settle(&mut self) {
        if self.pending != 0 {
            let times = std::mem::take(&mut self.pending);
            self.add_noted(self.last, times);
        }
    }

    /// Counts `times` draws that each add `n`.
    fn add_noted(&mut self, n: Noted, times: u64) {
        let Some(slot) = n.slot else { return };
        let slot = match slot {
            0 => &mut self.immediate,
            1 => &mut self.lists,
            _ => &mut self.arrays,
        };
        slot[0] += times;
        if !n.lit {
            return;
        }
        slot[1] += times;
        let [t, b, f, c, two, fl, own, w] = n.features.map(|x| u64::from(x) * times);
        self.textured += t;
        self.blended += b;
        self.fogged += f;
        self.color_material += c;
        self.two_sided += two;
        self.flat += fl;
        self.own_program += own;
        self.wireframe += w;
    }

    /// Adds another context's counts (its pending draws too).
    pub fn add(&mut self, o: &Census) {
        self.add_noted(o.last, o.pending);
        for (a, b) in [(&mut self.immediate, &o.immediate), (&mut self.lists, &o.lists), (&mut self.arrays, &o.arrays)]
        {
            a[0] += b[0];
            a[1] += b[1];
        }
        self.textured += o.textured;
        self.blended += o.blended;
        self.fogged += o.fogged;
        self.color_material += o.color_material;
        self.two_sided += o.two_sided;
        self.flat += o.flat;
        self.own_program += o.own_program;
        self.wireframe += o.wireframe;
        self.max_lights = self.max_lights.max(o.max_lights);
    }

    /// The report's lines: `key: value`, one a line.
    pub fn lines(&self, out: &mut String) {
        let w = "a String takes every write";
        for (k, v) in [("immediate", self.immediate), ("lists", self.lists), ("arrays", self.arrays)] {
            writeln!(out, "draws_{k}: {} ({} lit)", v[0], v[1]).expect(w);
        }
        for (k, v) in [
            ("textured", self.textured),
            ("blended", self.blended),
            ("fog", self.fogged),
            ("color_material", self.color_material),
            ("two_sided", self.two_sided),
            ("flat", self.flat),
            ("own_program", self.own_program),
            ("wireframe", self.wireframe),
        ] {
            writeln!(out, "lit_{k}: {v}").expect(w);
        }
        writeln!(out, "lights_max: {}", self.max_lights).expect(w);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_lit_draws_and_their_features() {
        let mut st = GlState::default();
        let mut c = Census::default();
        c.note(&st, &DrawKind::Immediate(e::TRIANGLES));
        st.set_enabled(e::LIGHTING, true);
        st.set_enabled(e::LIGHT0, true);
        st.set_enabled(e::LIGHT0 + 2, true);
        st.set_enabled(e::BLEND, true);
        c.note(&st, &DrawKind::Arrays);
        c.note(&st, &DrawKind::List { uniform: true, flat: false, vertex_material: false, repeatable: true });
        let one = summed(&c);
        assert_eq!((one.immediate, one.lists, one.arrays), ([1, 0], [1, 1], [1, 1]));
        assert_eq!((one.blended, one.textured, one.max_lights), (2, 0, 2));
        let mut sum = Census::default();
        sum.add(&c);
        sum.add(&c);
        assert_eq!((sum.lists, sum.blended, sum.max_lights), ([2, 2], 4, 2));
        let mut text = String::new();
        sum.lines(&mut text);
        assert!(text.contains("draws_lists: 2 (2 lit)\n") && text.contains("lit_blended: 4\n"), "{text}");
    }

    /// A repeated immediate-mode primitive counts as the full count would, and after another
    /// kind of draw the full count is taken.
    #[test]
    fn a_repeated_primitive_counts_as_a_noted_one() {
        let mut st = GlState::default();
        st.set_enabled(e::LIGHTING, true);
        st.set_enabled(e::FOG, true);
        let (mut full, mut again) = (Census::default(), Census::default());
        let list = DrawKind::List { uniform: true, flat: false, vertex_material: false, repeatable: true };
        for k in 0..5 {
            let kind = if k == 2 { list } else { DrawKind::Immediate(e::TRIANGLES) };
            full.note(&st, &kind);
            match kind {
                DrawKind::Immediate(m) if k > 0 => again.note_immediate_again(&st, m),
                _ => again.note(&st, &kind),
            }
        }
        let (again, full) = (summed(&again), summed(&full));
        assert_eq!((again.immediate, again.lists, again.fogged), (full.immediate, full.lists, full.fogged));
        assert_eq!((again.immediate, again.fogged), ([4, 4], 5));
    }

    /// The glBegin lane's count: `n` repeats of the last immediate-mode primitive count as `n`
    /// noted ones, features too; after another kind of draw, none (it is not the last).
    #[test]
    fn lane_repeats_count_as_noted_primitives() {
        let mut st = GlState::default();
        st.set_enabled(e::LIGHTING, true);
        st.set_enabled(e::BLEND, true);
        let (mut full, mut lane) = (Census::default(), Census::default());
        for _ in 0..8 {
            full.note(&st, &DrawKind::Immediate(e::QUADS));
        }
        lane.note(&st, &DrawKind::Immediate(e::QUADS));
        assert!(lane.last_immediate());
        lane.note_immediate_repeats(7);
        let (l, f) = (summed(&lane), summed(&full));
        assert_eq!((l.immediate, l.blended), (f.immediate, f.blended));
        assert_eq!(l.immediate, [8, 8]);
        lane.note(&st, &DrawKind::Arrays);
        assert!(!lane.last_immediate());
        lane.note_immediate_repeats(5);
        let l = summed(&lane);
        assert_eq!((l.immediate, l.arrays, l.blended), ([8, 8], [1, 1], 9));
    }

    /// The counts as the report sums them (`crate::context::counts`).
    fn summed(c: &Census) -> Census {
        let mut t = Census::default();
        t.add(c);
        t
    }
}
