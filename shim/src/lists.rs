//! A share group's display lists: the model's recorded state effects (`celgl::ops`), and a
//! per-list summary computed once and dropped when the list is recompiled or deleted, so that
//! a glCallList of a list whose ops cannot change the shading key costs no walk on a copy of
//! the state (two `GlState` clones) and no lookup through SipHash.

use celgl::gl;
use celgl::ops::{DisplayLists, StateOp, MAX_WALK_OPS};

pub use celgl::fxhash::{FxHashMap, FxHashSet, FxHasher};

/// What a list's execution needs from the model, for a list none of whose ops can change the
/// shading key (`StateOp::may_change_key`, glShadeModel aside: the key does not include it)
/// and that calls no other list: its first draw then sees the key and everything the plan
/// reads as they are when it is called, except the shade model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Summary {
    /// The list draws something.
    pub draws: bool,
    /// The shade model at its first draw, when the list sets it before.
    pub first_shade: Option<u32>,
    /// Some draw is flat-shaded when it is called under GL_SMOOTH, and under GL_FLAT.
    pub flat: [bool; 2],
    /// No op of the list changes the lights or the material (its only such ops can be
    /// materials: the others may change the key): its draws see the caller's. (A list that
    /// sets its material before drawing, as glxgears' gears do, measured no cheaper with the
    /// model's uniforms taken from its first draw's state: 4.15 -> 4.20 M a frame, the copy
    /// of the state and the uniforms set again at each call.)
    pub lights_fixed: bool,
}

impl Summary {
    /// The summary of a list's ops; None when it does not qualify (the caller walks it).
    pub fn of(ops: &[StateOp]) -> Option<Summary> {
        if ops.len() >= MAX_WALK_OPS {
            return None; // the walk's budget decides such a list
        }
        let mut s = Summary { draws: false, first_shade: None, flat: [false; 2], lights_fixed: true };
        let mut shade = [gl::SMOOTH, gl::FLAT];
        for op in ops {
            match *op {
                // Nested lists, and a material changed inside a primitive (the program then
                // reads the material from attributes): the walk decides.
                // A texture bound in the list decides whether its first draw is textured.
                StateOp::CallList(_)
                | StateOp::CallListOffset(_)
                | StateOp::MaterialInPrimitive
                | StateOp::Switch(_)
                | StateOp::BindTexture(..) => return None,
                StateOp::ShadeModel(m) if m == gl::FLAT || m == gl::SMOOTH => {
                    shade = [m; 2];
                    if !s.draws {
                        s.first_shade = Some(m);
                    }
                }
                StateOp::ShadeModel(_) => {} // GL_INVALID_ENUM: the model ignores it too
                StateOp::Draw => {
                    s.draws = true;
                    for (f, &m) in s.flat.iter_mut().zip(&shade) {
                        *f |= m == gl::FLAT;
                    }
                }
                ref o if o.may_change_key() => return None,
                ref o if o.changes_lighting() => s.lights_fixed = false,
                _ => {}
            }
        }
        Some(s)
    }
}

/// The display lists of one share group, with their summaries.
#[derive(Default)]
pub struct Lists {
    ops: DisplayLists,
    summaries: FxHashMap<u32, Option<Summary>>,
    /// celgl's switch lists (`StateOp::Switch`) and what each holds now.
    switches: FxHashMap<u32, SwitchContent>,
    /// Switch lists made (empty) before the program's glNewList, for the lists it compiles
    /// to call ([`Lists::top_up`], [`Lists::new_switch`]): a list cannot be made while another
    /// compiles, and Mesa 22.3 crashes at glEndList where the list calls one that does not
    /// exist yet and is replayed through its loopback (an attribute first given after a
    /// primitive's first vertex since the list's start or its last glCallList, or a glEndList
    /// inside a primitive): `replace_op_vertex_list_recursively` follows every list it calls,
    /// a missing one as a null pointer.
    spare: Vec<u32>,
    /// Switches the list compiling now took, and the most one list's compile took.
    taken_now: usize,
    most_taken: usize,
    /// Switch lists of replaced or deleted lists, for the driver to delete.
    dropped: Vec<u32>,
    /// Switch names the program compiled or deleted itself: never recorded again (the
    /// lists holding them draw stock).
    lost: FxHashSet<u32>,
    /// The next switch name to try.
    next_switch: u32,
    /// The lists' creases (`crate::draw::crease`), where they have some.
    creases: FxHashMap<u32, crate::draw::crease::ListCreases>,
    /// The list compiling now holds a glBegin of a mode GL rejects: no switch list goes into
    /// it. Mesa 22.3 crashed at glEndList on a list that held such a glBegin followed by a
    /// glCallList of a list not made yet (what a switch was until glEndList before the spare
    /// ones, [`Lists::top_up`]; kept: such a list's draws after a change of the shading state
    /// go without a switch, as before).
    no_switches: bool,
}

/// What a switch list holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SwitchContent {
    /// Nothing: the list around it executes as the program compiled it.
    Empty,
    /// glUseProgram of this name (0: fixed function).
    Program(u32),
}

/// Where celgl's switch list names start: far above the names programs pick themselves
/// (small integers), so one the program compiles without glGenLists is not one of them.
pub const SWITCH_NAMES: u32 = 0x4000_0000;

/// The fewest spare switch lists before a program's glNewList. A compile that needs more than
/// there are draws its list stock (no list can be made while one compiles); xscreensaver's
/// lament takes 527 in one list, which the last submission's first pool of 8 left stock.
/// 1024 empty lists cost Mesa about 100 kB and some 1024 glNewList/glEndList pairs at the
/// program's first glNewList.
pub const MIN_SPARE: usize = 1024;

impl Lists {
    /// A switch list for the list compiling now to call: one of the spare ones, which exist
    /// in the driver (empty). None when none is left (the list's draws after this point then
    /// go without a switch: a run of it whose keys differ draws stock).
    pub fn new_switch(&mut self) -> Option<u32> {
        if self.no_switches {
            return None;
        }
        let n = self.spare.pop()?;
        self.taken_now += 1;
        Some(n)
    }

    /// Before the program's glNewList: new switch names, for the caller to make in the driver
    /// now (each an empty list), so that the spare ones number twice the most one compile
    /// took (at least [`MIN_SPARE`], at most 8192). Each is one neither the model nor the
    /// driver (`in_use`, glIsList) has, from [`SWITCH_NAMES`] up.
    pub fn top_up(&mut self, in_use: impl Fn(u32) -> bool) -> Vec<u32> {
        let want = (2 * self.most_taken).clamp(MIN_SPARE, 8192);
        let mut made = Vec::new();
        let mut n = self.next_switch.max(SWITCH_NAMES);
        for _ in 0..4 * want {
            if self.spare.len() + made.len() >= want {
                break;
            }
            let free = !self.ops.contains(n) && !self.switches.contains_key(&n) && !self.lost.contains(&n);
            if free && !in_use(n) {
                made.push(n);
            }
            n = n.wrapping_add(1).max(SWITCH_NAMES);
        }
        self.next_switch = n;
        for &m in &made {
            self.switches.insert(m, SwitchContent::Empty);
            self.spare.push(m);
        }
        made
    }

    /// Names from [`Lists::top_up`] whose lists the driver did not make: no spares after all.
    pub fn not_made(&mut self, names: &[u32]) {
        for n in names {
            self.switches.remove(n);
        }
        self.spare.retain(|n| !names.contains(n));
    }

    /// Switch lists of replaced or deleted lists, to delete in the driver now.
    pub fn take_dropped(&mut self) -> Vec<u32> {
        std::mem::take(&mut self.dropped)
    }

    /// What switch list `n` holds; None: not one (or lost).
    pub fn switch(&self, n: u32) -> Option<SwitchContent> {
        self.switches.get(&n).copied()
    }

    /// Switch list `n` now holds `c`.
    pub fn set_switch(&mut self, n: u32, c: SwitchContent) {
        if let Some(s) = self.switches.get_mut(&n) {
            *s = c;
        }
    }

    /// The switch lists that hold something.
    pub fn full_switches(&self) -> Vec<u32> {
        self.switches.iter().filter(|(_, c)| **c != SwitchContent::Empty).map(|(&n, _)| n).collect()
    }

    /// The program compiles (or deletes) list names `first .. first + range` itself: the
    /// switch lists among them are no longer celgl's.
    pub fn program_takes(&mut self, first: u32, range: u32) {
        let end = first as u64 + range as u64;
        let mine = |n: u32| (n as u64) >= first as u64 && (n as u64) < end;
        let taken: Vec<u32> = self.switches.keys().copied().filter(|&n| mine(n)).collect();
        for n in taken {
            self.switches.remove(&n);
            self.lost.insert(n);
        }
        self.dropped.retain(|&n| !mine(n));
        self.spare.retain(|&n| !mine(n));
    }

    /// Whether switch name `n` was taken by the program.
    pub fn lost(&self, n: u32) -> bool {
        self.lost.contains(&n)
    }
}

impl Lists {
    /// The summary of list `l` (None: unknown, or it does not qualify), computed on first use.
    pub fn summary(&mut self, l: u32) -> Option<Summary> {
        if let Some(s) = self.summaries.get(&l) {
            return *s;
        }
        let s = Summary::of(self.ops.ops(l)?);
        self.summaries.insert(l, s);
        s
    }

    /// A glBegin of `mode` compiled into the list being compiled: one GL rejects keeps switch
    /// lists out of the rest of it (see `no_switches`).
    pub fn compiled_begin(&mut self, mode: u32) {
        if celgl::split::output_for(mode).is_none() {
            self.no_switches = true;
        }
    }

    /// glNewList: a list starts compiling (`begin` records it).
    pub fn compile_start(&mut self, list: u32) {
        self.no_switches = false;
        self.taken_now = 0;
        self.ops.begin(list);
    }

    /// The list being compiled draws vertices whose normals celgl cannot read.
    pub fn mark_odd(&mut self) {
        self.ops.mark_odd();
    }

    /// Whether list `l`'s draws keep plain input for the lean toon program
    /// (`DisplayLists::plain`).
    pub fn plain(&self, l: u32) -> bool {
        self.ops.plain(l)
    }

    /// glEndList: the list is replaced, its summary dropped (and its old switch lists).
    pub fn end(&mut self) -> Option<u32> {
        self.no_switches = false;
        self.most_taken = self.most_taken.max(std::mem::take(&mut self.taken_now));
        if let Some(l) = self.ops.compiling_name() {
            let old: Vec<u32> = self.ops.switches_of(l).collect();
            self.drop_switches(old);
        }
        let l = self.ops.end()?;
        self.summaries.remove(&l);
        Some(l)
    }

    fn drop_switches(&mut self, names: Vec<u32>) {
        for n in names {
            if self.switches.remove(&n).is_some() {
                self.dropped.push(n);
            }
        }
    }

    /// glDeleteLists: the lists, their summaries and creases go (and their switch lists).
    pub fn delete(&mut self, first: u32, range: i32) {
        let old = self.ops.switches_in_range(first, range);
        self.drop_switches(old);
        self.ops.delete(first, range);
        let end = first as u64 + range.max(0) as u64;
        self.summaries.retain(|&k, _| (k as u64) < first as u64 || (k as u64) >= end);
        self.creases.retain(|&k, _| (k as u64) < first as u64 || (k as u64) >= end);
    }

    /// glEndList of list `l`: its creases replace the old ones (none: removed).
    pub fn set_creases(&mut self, l: u32, creases: crate::draw::crease::ListCreases) {
        if creases.is_empty() || l == 0 {
            self.creases.remove(&l);
        } else {
            self.creases.insert(l, creases);
        }
    }

    /// List `l`'s creases.
    pub fn creases(&self, l: u32) -> Option<&crate::draw::crease::ListCreases> {
        self.creases.get(&l)
    }

    /// Whether any list has creases.
    pub fn has_creases(&self) -> bool {
        !self.creases.is_empty()
    }
}

impl std::ops::Deref for Lists {
    type Target = DisplayLists;
    fn deref(&self) -> &DisplayLists {
        &self.ops
    }
}

impl std::ops::DerefMut for Lists {
    /// For recording (`begin`, `record`): a list's ops change only at `end`, which drops its
    /// summary.
    fn deref_mut(&mut self) -> &mut DisplayLists {
        &mut self.ops
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Vec3, Vec4};

    #[test]
    fn summaries_follow_the_shade_model_and_refuse_key_changes() {
        let n = StateOp::Normal(Vec3::Z);
        let flat = StateOp::ShadeModel(gl::FLAT);
        let smooth = StateOp::ShadeModel(gl::SMOOTH);
        let gears = [flat.clone(), n.clone(), StateOp::Draw, smooth.clone(), StateOp::Draw];
        assert_eq!(
            Summary::of(&gears),
            Some(Summary { draws: true, first_shade: Some(gl::FLAT), flat: [true, true], lights_fixed: true })
        );
        let plain = [StateOp::Color(Vec4::ONE), StateOp::Draw];
        assert_eq!(
            Summary::of(&plain),
            Some(Summary { draws: true, first_shade: None, flat: [false, true], lights_fixed: true })
        );
        let late = [StateOp::Draw, smooth];
        assert_eq!(
            Summary::of(&late),
            Some(Summary { draws: true, first_shade: None, flat: [false, true], lights_fixed: true })
        );
        assert_eq!(
            Summary::of(&[n]),
            Some(Summary { draws: false, first_shade: None, flat: [false; 2], lights_fixed: true })
        );
        assert_eq!(Summary::of(&[StateOp::Enable(gl::LIGHT1, true), StateOp::Draw]), None);
        assert_eq!(Summary::of(&[StateOp::CallList(3)]), None);
        // A material anywhere in the list: its draws do not all see the caller's.
        let red = StateOp::Material(gl::FRONT, gl::DIFFUSE, [1.0, 0.0, 0.0, 1.0], 0);
        assert!(!Summary::of(&[red.clone(), StateOp::Draw]).is_some_and(|s| s.lights_fixed));
        assert!(!Summary::of(&[StateOp::Draw, red]).is_some_and(|s| s.lights_fixed));
        assert_eq!(Summary::of(&[StateOp::Draw, StateOp::MaterialInPrimitive]), None);
    }

    #[test]
    fn a_recompiled_or_deleted_list_loses_its_summary() {
        let mut l = Lists::default();
        l.begin(1);
        l.record(StateOp::Draw);
        l.end();
        assert!(l.summary(1).is_some_and(|s| s.draws));
        l.begin(1);
        l.record(StateOp::Enable(gl::FOG, true));
        l.record(StateOp::Draw);
        l.end();
        assert_eq!(l.summary(1), None, "recompiled: the old summary is gone");
        l.begin(2);
        l.record(StateOp::Draw);
        l.end();
        assert!(l.summary(2).is_some());
        l.delete(2, 1);
        assert_eq!(l.summary(2), None);
    }

    /// The summary against the model's own walk (`DisplayLists::run`), on lists of random ops
    /// (fixed seed) called under both shade models with lighting on: where a summary exists,
    /// the walk agrees on everything the call needs from it.
    #[test]
    fn summaries_agree_with_the_walk() {
        use celgl::shading::ShadingKey;
        use celgl::state::GlState;
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = |n: u64| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed % n
        };
        let (mut checked, mut refused) = (0, 0);
        for _ in 0..2000 {
            let ops: Vec<StateOp> = (0..next(8))
                .map(|_| match next(8) {
                    0 => StateOp::ShadeModel(gl::FLAT),
                    1 => StateOp::ShadeModel(gl::SMOOTH),
                    2 | 3 => StateOp::Draw,
                    4 => StateOp::Normal(Vec3::new(next(3) as f32, 1.0, 0.0)),
                    5 => StateOp::Material(gl::FRONT, gl::DIFFUSE, [0.5; 4], 4),
                    6 => StateOp::PushMatrix,
                    _ => StateOp::Enable(gl::LIGHT0 + next(2) as u32, next(2) == 0),
                })
                .collect();
            let mut l = Lists::default();
            l.begin(7);
            ops.iter().for_each(|o| l.record(o.clone()));
            l.end();
            let Some(s) = l.summary(7) else {
                refused += 1;
                continue;
            };
            for entry in [gl::SMOOTH, gl::FLAT] {
                let mut st = GlState::default();
                st.apply(&StateOp::Enable(gl::LIGHTING, true));
                st.apply(&StateOp::Enable(gl::LIGHT0, true));
                st.apply(&StateOp::ShadeModel(entry));
                let run = l.run([7], &st);
                assert!(run.uniform, "{ops:?}");
                assert_eq!(run.first.is_some(), s.draws, "{ops:?}");
                if let Some(first) = run.first {
                    assert_eq!(ShadingKey::of(&first), ShadingKey::of(&st), "{ops:?}");
                    assert_eq!(first.shade_model, s.first_shade.unwrap_or(entry), "{ops:?}");
                    assert_eq!(run.flat, s.flat[(entry == gl::FLAT) as usize], "{ops:?}");
                }
                checked += 1;
            }
        }
        assert!(checked > 500 && refused > 500, "{checked} checked, {refused} refused");
    }
}
