//! The model `celgl view` shows: a Wavefront OBJ (with its MTL materials) read with tobj,
//! checked line by line first so that a bad file gets one message naming the file and the
//! line; the triangles grouped by material, with smooth normals computed (crease angle) where
//! the model has none, and scaled into the unit sphere. GL-free, so unit-tested here.

use std::fmt;
use std::io::{BufRead, Read};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Why a model could not be read: the file, the line (1-based) where there is one, and what.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadError {
    pub file: String,
    pub line: Option<usize>,
    pub what: String,
}

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{l}: {}", self.file, self.what),
            None => write!(f, "{}: {}", self.file, self.what),
        }
    }
}

impl LoadError {
    fn at(file: &str, line: usize, what: impl Into<String>) -> LoadError {
        LoadError { file: file.to_string(), line: Some(line), what: what.into() }
    }
    fn whole(file: &str, what: impl Into<String>) -> LoadError {
        LoadError { file: file.to_string(), line: None, what: what.into() }
    }
}

/// A material as GL takes it (glMaterial, front and back): RGBA colours and the shininess.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    pub name: String,
    pub ambient: [f32; 4],
    pub diffuse: [f32; 4],
    pub specular: [f32; 4],
    pub shininess: f32,
}

impl Material {
    /// GL's default material (spec 2.14.1), for faces with none.
    pub fn gl_default() -> Material {
        Material {
            name: "(default)".into(),
            ambient: [0.2, 0.2, 0.2, 1.0],
            diffuse: [0.8, 0.8, 0.8, 1.0],
            specular: [0.0, 0.0, 0.0, 1.0],
            shininess: 0.0,
        }
    }

    /// An MTL material: Ka, Kd, Ks clamped to 0..1 (GL's default where one is absent), d as
    /// alpha, Ns clamped to GL's 0..128.
    fn from_mtl(m: &tobj::Material) -> Material {
        let d = Material::gl_default();
        let alpha = m.dissolve.unwrap_or(1.0).clamp(0.0, 1.0);
        let rgba = |c: Option<[f32; 3]>, def: [f32; 4]| match c {
            Some([r, g, b]) => [r.clamp(0.0, 1.0), g.clamp(0.0, 1.0), b.clamp(0.0, 1.0), alpha],
            None => [def[0], def[1], def[2], alpha],
        };
        Material {
            name: m.name.clone(),
            ambient: rgba(m.ambient, d.ambient),
            diffuse: rgba(m.diffuse, d.diffuse),
            specular: rgba(m.specular, d.specular),
            shininess: m.shininess.unwrap_or(0.0).clamp(0.0, 128.0),
        }
    }
}

/// The triangles of one material, as a triangle soup: three corners per triangle.
#[derive(Debug, Clone, Default)]
pub struct Group {
    pub material: usize,
    pub positions: Vec<[f32; 3]>,
    pub normals: Vec<[f32; 3]>,
}

#[derive(Debug, Clone)]
pub struct Model {
    pub name: String,
    pub materials: Vec<Material>,
    /// One per material used, in the order of `materials`.
    pub groups: Vec<Group>,
    pub triangles: usize,
    /// Triangles whose normals were computed (the model had none for them).
    pub computed_normals: usize,
}

/// Where the model comes from: a file, or text in memory (the built-in model), whose MTL
/// files are looked up by name among `mtl`.
pub enum Source<'a> {
    File(&'a Path),
    Memory { name: &'a str, obj: &'a str, mtl: &'a [(&'a str, &'a str)] },
}

/// Reports progress on stderr for big inputs: one line rewritten in place.
pub struct Progress {
    total: u64,
    shown: u64,
    label: String,
    on: bool,
    start: Instant,
}

impl Progress {
    /// Shown only for inputs of at least 4 MiB, and only when `enabled`.
    pub fn new(label: impl Into<String>, total: u64, enabled: bool) -> Progress {
        Progress { total, shown: u64::MAX, label: label.into(), on: enabled && total >= 4 << 20, start: Instant::now() }
    }
    pub fn at(&mut self, done: u64) {
        if !self.on || self.total == 0 {
            return;
        }
        let pct = (done.min(self.total) * 100 / self.total).min(100);
        if pct != self.shown {
            self.shown = pct;
            eprint!("\rcelgl view: {} {pct:3}%", self.label);
        }
    }
    pub fn done(&mut self) {
        if self.on && self.shown != u64::MAX {
            eprintln!("\rcelgl view: {} 100% ({:.1} s)", self.label, self.start.elapsed().as_secs_f64());
            self.shown = u64::MAX;
        }
    }
}

/// The bytes of an input file, refused with a message naming it when it cannot be read.
fn read_file(path: &Path, what: &str) -> Result<Vec<u8>, LoadError> {
    let name = path.display().to_string();
    let meta = std::fs::metadata(path)
        .map_err(|e| LoadError::whole(&name, format!("cannot read the {what}: {}", io_why(&e))))?;
    if meta.is_dir() {
        return Err(LoadError::whole(&name, format!("is a folder, not an {what}")));
    }
    let mut f = std::fs::File::open(path)
        .map_err(|e| LoadError::whole(&name, format!("cannot read the {what}: {}", io_why(&e))))?;
    let mut v = Vec::with_capacity(meta.len() as usize);
    f.read_to_end(&mut v).map_err(|e| LoadError::whole(&name, format!("cannot read the {what}: {}", io_why(&e))))?;
    Ok(v)
}

/// An I/O error in words, without Rust's "(os error N)".
fn io_why(e: &std::io::Error) -> String {
    match e.kind() {
        std::io::ErrorKind::NotFound => "no such file".into(),
        std::io::ErrorKind::PermissionDenied => "permission denied".into(),
        _ => {
            let s = e.to_string();
            s.split(" (os error").next().unwrap_or(&s).to_string()
        }
    }
}

/// The lines of a text, numbered from 1; a line that is not UTF-8 is refused.
fn lines<'a>(file: &'a str, bytes: &'a [u8]) -> impl Iterator<Item = Result<(usize, usize, &'a str), LoadError>> + 'a {
    let mut offset = 0usize;
    bytes.split(|&b| b == b'\n').enumerate().map(move |(i, l)| {
        let start = offset;
        offset += l.len() + 1;
        let l = l.strip_suffix(b"\r").unwrap_or(l);
        std::str::from_utf8(l)
            .map(|s| (i + 1, start, s))
            .map_err(|_| LoadError::at(file, i + 1, "this line is not UTF-8 text"))
    })
}

fn number(file: &str, line: usize, tok: &str, what: &str) -> Result<f32, LoadError> {
    match tok.parse::<f32>() {
        Ok(x) if x.is_finite() => Ok(x),
        Ok(_) => Err(LoadError::at(file, line, format!("{what}: '{tok}' is not a finite number"))),
        Err(_) => Err(LoadError::at(file, line, format!("{what}: '{tok}' is not a number"))),
    }
}

/// Checks one face corner `v`, `v/vt`, `v//vn` or `v/vt/vn` against the counts so far
/// (negative indices count back from the last one, as OBJ has them).
fn check_corner(file: &str, line: usize, tok: &str, counts: [usize; 3]) -> Result<(), LoadError> {
    const KIND: [&str; 3] = ["vertex", "texture coordinate", "normal"];
    const KINDS: [&str; 3] = ["vertices", "texture coordinates", "normals"];
    let parts: Vec<&str> = tok.split('/').collect();
    if parts.len() > 3 || parts[0].is_empty() {
        return Err(LoadError::at(file, line, format!("'{tok}' is not a face corner (v, v/vt, v//vn or v/vt/vn)")));
    }
    for (k, p) in parts.iter().enumerate() {
        if p.is_empty() {
            continue;
        }
        let i: i64 = p
            .parse()
            .map_err(|_| LoadError::at(file, line, format!("face corner '{tok}': '{p}' is not a whole number")))?;
        let n = counts[k] as i64;
        let ok = if i > 0 { i <= n } else { i < 0 && -i <= n };
        if !ok {
            let kinds = if n == 1 { KIND[k] } else { KINDS[k] };
            return Err(LoadError::at(
                file,
                line,
                format!("face corner '{tok}': {} index {i} is out of range ({n} {kinds} defined so far)", KIND[k]),
            ));
        }
    }
    Ok(())
}

/// Checks an MTL text line by line: what tobj would refuse (or, for Ka/Kd/Ks/Ke with fewer
/// than three numbers, panic on) is refused here with its line.
fn check_mtl(file: &str, bytes: &[u8]) -> Result<usize, LoadError> {
    let mut materials = 0;
    for l in lines(file, bytes) {
        let (n, _, text) = l?;
        let mut toks = text.split_whitespace();
        let Some(key) = toks.next() else { continue };
        let rest: Vec<&str> = toks.collect();
        match key {
            k if k.starts_with('#') => {}
            "newmtl" => {
                if rest.is_empty() {
                    return Err(LoadError::at(file, n, "newmtl needs a material name"));
                }
                materials += 1;
            }
            "Ka" | "Kd" | "Ks" | "Ke" => {
                if rest.first() == Some(&"spectral") || rest.first() == Some(&"xyz") {
                    return Err(LoadError::at(file, n, format!("{key} {}: only RGB colours are read", rest[0])));
                }
                if rest.len() < 3 {
                    return Err(LoadError::at(file, n, format!("{key} needs 3 numbers (r g b), got {}", rest.len())));
                }
                for t in &rest[..3] {
                    number(file, n, t, key)?;
                }
            }
            "Ns" | "Ni" | "d" | "Tr" => {
                let t = rest.first().ok_or_else(|| LoadError::at(file, n, format!("{key} needs a number")))?;
                number(file, n, t, key)?;
            }
            "illum" => {
                let t = rest.first().ok_or_else(|| LoadError::at(file, n, "illum needs a whole number")).copied()?;
                t.parse::<u8>()
                    .map_err(|_| LoadError::at(file, n, format!("illum: '{t}' is not a whole number 0..255")))?;
            }
            k if (k.starts_with("map_") || ["bump", "disp", "decal", "refl"].contains(&k)) && rest.is_empty() => {
                return Err(LoadError::at(file, n, format!("{key} needs a file name")));
            }
            _ => {}
        }
    }
    Ok(materials)
}

/// Finds an MTL file by the name an OBJ gives: (its name to show, its bytes), or why not.
type MtlOf<'a> = dyn Fn(&str) -> Result<(String, Vec<u8>), String> + 'a;

/// What the check found: the MTL files named (and their text), the faces.
struct Checked {
    mtls: Vec<(String, Vec<u8>)>,
    faces: usize,
    /// Faces with a corner that has no normal index (tobj would give it its neighbour's).
    faces_without_normals: usize,
}

/// Checks the OBJ line by line before tobj reads it, so that every error names its line.
fn check_obj(file: &str, bytes: &[u8], mtl_of: &MtlOf, progress: &mut Progress) -> Result<Checked, LoadError> {
    if bytes.iter().all(|b| b.is_ascii_whitespace()) {
        return Err(LoadError::whole(file, "is empty"));
    }
    let mut counts = [0usize; 3];
    let mut faces = 0;
    let mut faces_without_normals = 0;
    let mut mtls: Vec<(String, Vec<u8>)> = Vec::new();
    for l in lines(file, bytes) {
        let (n, offset, text) = l?;
        if n % 4096 == 0 {
            progress.at(offset as u64);
        }
        let mut toks = text.split_whitespace();
        let Some(key) = toks.next() else { continue };
        let rest: Vec<&str> = toks.collect();
        match key {
            k if k.starts_with('#') => {}
            "v" => {
                // x y z, optionally w or r g b (what tobj reads).
                if !matches!(rest.len(), 3 | 4 | 6) {
                    return Err(LoadError::at(
                        file,
                        n,
                        format!("a vertex needs 3 numbers (x y z, then optionally w or r g b), got {}", rest.len()),
                    ));
                }
                for t in &rest {
                    number(file, n, t, "vertex")?;
                }
                if rest.len() == 4 && number(file, n, rest[3], "vertex")? == 0.0 {
                    return Err(LoadError::at(file, n, "vertex: w is 0"));
                }
                counts[0] += 1;
            }
            "vt" => {
                if rest.len() < 2 {
                    return Err(LoadError::at(
                        file,
                        n,
                        format!("a texture coordinate needs 2 numbers (u v), got {}", rest.len()),
                    ));
                }
                for t in &rest {
                    number(file, n, t, "texture coordinate")?;
                }
                counts[1] += 1;
            }
            "vn" => {
                if rest.len() != 3 {
                    return Err(LoadError::at(
                        file,
                        n,
                        format!("a normal needs 3 numbers (x y z), got {}", rest.len()),
                    ));
                }
                for t in &rest {
                    number(file, n, t, "normal")?;
                }
                counts[2] += 1;
            }
            "f" => {
                if rest.len() < 3 {
                    return Err(LoadError::at(file, n, format!("a face needs at least 3 corners, got {}", rest.len())));
                }
                for t in &rest {
                    check_corner(file, n, t, counts)?;
                }
                faces += 1;
                if rest.iter().any(|t| t.split('/').nth(2).is_none_or(str::is_empty)) {
                    faces_without_normals += 1;
                }
            }
            "l" | "p" => {
                for t in &rest {
                    check_corner(file, n, t, counts)?;
                }
            }
            "mtllib" => {
                let name = text.trim_start()[6..].trim();
                if name.is_empty() {
                    return Err(LoadError::at(file, n, "mtllib needs a file name"));
                }
                let (shown, text) = mtl_of(name).map_err(|e| LoadError::at(file, n, e))?;
                check_mtl(&shown, &text)?;
                mtls.push((name.to_string(), text));
            }
            "usemtl" if rest.is_empty() => {
                return Err(LoadError::at(file, n, "usemtl needs a material name"));
            }
            _ => {}
        }
    }
    if faces == 0 {
        return Err(LoadError::whole(file, "has no faces (f lines): nothing to show"));
    }
    Ok(Checked { mtls, faces, faces_without_normals })
}

/// A reader that counts the lines tobj has taken, so that an error tobj finds (after the
/// check let the file through) still names its line.
struct Counting<'a> {
    inner: &'a [u8],
    consumed: usize,
    newlines: usize,
    progress: Option<Progress>,
}

impl Read for Counting<'_> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.fill_buf()?.len().min(buf.len());
        buf[..n].copy_from_slice(&self.inner[self.consumed..self.consumed + n]);
        self.consume(n);
        Ok(n)
    }
}

impl BufRead for Counting<'_> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        Ok(&self.inner[self.consumed..])
    }
    fn consume(&mut self, amt: usize) {
        let amt = amt.min(self.inner.len() - self.consumed);
        self.newlines += self.inner[self.consumed..self.consumed + amt].iter().filter(|&&b| b == b'\n').count();
        let before = self.consumed >> 20;
        self.consumed += amt;
        if let Some(p) = self.progress.as_mut().filter(|_| self.consumed >> 20 != before) {
            p.at(self.consumed as u64);
        }
    }
}

impl Counting<'_> {
    /// The line being read when tobj stopped: the last one taken.
    fn line(&self) -> usize {
        if self.consumed > 0 && self.inner[self.consumed - 1] == b'\n' {
            self.newlines
        } else {
            self.newlines + 1
        }
    }
}

fn tobj_why(e: tobj::LoadError) -> String {
    format!("{e} (tobj)")
}

/// Runs `f`, turning a panic into an error and keeping the panic's message off stderr.
fn no_panic<T>(f: impl FnOnce() -> T) -> Option<T> {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    std::panic::set_hook(hook);
    r.ok()
}

/// Reads and checks a model, groups its triangles by material, computes normals unless every
/// face corner has one (faces meeting at more than `crease_deg` degrees keep a hard edge),
/// and scales it
/// into the unit sphere around the origin.
pub fn load(src: &Source, crease_deg: f32, show_progress: bool) -> Result<Model, LoadError> {
    let (name, bytes, dir): (String, Vec<u8>, Option<PathBuf>) = match src {
        Source::File(p) => (p.display().to_string(), read_file(p, "OBJ file")?, p.parent().map(Path::to_path_buf)),
        Source::Memory { name, obj, .. } => (name.to_string(), obj.as_bytes().to_vec(), None),
    };
    let mtl_of = |lib: &str| -> Result<(String, Vec<u8>), String> {
        match src {
            Source::File(_) => {
                let p = dir.as_deref().unwrap_or(Path::new("")).join(lib);
                read_file(&p, "MTL file")
                    .map(|b| (p.display().to_string(), b))
                    .map_err(|e| format!("the material library '{lib}' cannot be read ({}: {})", p.display(), e.what))
            }
            Source::Memory { mtl, .. } => mtl
                .iter()
                .find(|(n, _)| *n == lib)
                .map(|(n, t)| (n.to_string(), t.as_bytes().to_vec()))
                .ok_or_else(|| format!("the material library '{lib}' is not built in")),
        }
    };
    let mut progress = Progress::new(format!("checking {name}"), bytes.len() as u64, show_progress);
    let checked = check_obj(&name, &bytes, &mtl_of, &mut progress)?;
    progress.done();

    // tobj reads what the check let through; its materials come from the texts read above.
    let opts = tobj::LoadOptions { triangulate: true, single_index: false, ignore_points: true, ignore_lines: true };
    let reading = Progress::new(format!("reading {name}"), bytes.len() as u64, show_progress);
    let mut reader = Counting { inner: &bytes, consumed: 0, newlines: 0, progress: Some(reading) };
    let mtl_error = std::cell::RefCell::new(None::<LoadError>);
    let loaded = no_panic(|| {
        tobj::load_obj_buf(&mut reader, &opts, |p| {
            let lib = p.to_string_lossy();
            let Some((_, text)) = checked.mtls.iter().find(|(n, _)| *n == lib) else {
                return Err(tobj::LoadError::OpenFileFailed);
            };
            let mut r = Counting { inner: text, consumed: 0, newlines: 0, progress: None };
            let res = tobj::load_mtl_buf(&mut r);
            if let Err(e) = &res {
                *mtl_error.borrow_mut() = Some(LoadError::at(&lib, r.line(), tobj_why(*e)));
            }
            res
        })
    });
    let line = reader.line();
    if let Some(p) = reader.progress.as_mut() {
        p.done();
    }
    let (models, materials) = match loaded {
        None => return Err(LoadError::whole(&name, "the OBJ reader failed on this file")),
        Some(Err(e)) => return Err(LoadError::at(&name, line, tobj_why(e))),
        Some(Ok(r)) => r,
    };
    if let Some(e) = mtl_error.into_inner() {
        return Err(e);
    }
    let mtl_materials = materials.map_err(|e| LoadError::whole(&name, tobj_why(e)))?;

    let mut mats: Vec<Material> = mtl_materials.iter().map(Material::from_mtl).collect();
    let default_slot = mats.len();
    mats.push(Material::gl_default());
    let mut groups: Vec<Group> = (0..mats.len()).map(|m| Group { material: m, ..Group::default() }).collect();
    let mut computed = 0;
    let mut triangles = 0;
    for m in &models {
        let mesh = &m.mesh;
        let pos: Vec<[f32; 3]> = mesh.positions.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let tris: Vec<[u32; 3]> = mesh.indices.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        // The file's normals only where every face of the file has them at every corner:
        // tobj fills a missing one with the previous corner's, which would be wrong.
        let has_normals = checked.faces_without_normals == 0
            && !mesh.normals.is_empty()
            && mesh.normal_indices.len() == mesh.indices.len();
        let normals: Vec<[f32; 3]> = if has_normals {
            let nrm: Vec<[f32; 3]> = mesh.normals.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
            mesh.normal_indices.iter().map(|&i| nrm.get(i as usize).copied().unwrap_or([0.0, 0.0, 1.0])).collect()
        } else {
            computed += tris.len();
            smooth_normals(&pos, &tris, crease_deg)
        };
        let slot = mesh.material_id.filter(|&i| i < default_slot).unwrap_or(default_slot);
        let g = &mut groups[slot];
        for (t, tri) in tris.iter().enumerate() {
            for k in 0..3 {
                g.positions.push(pos.get(tri[k] as usize).copied().unwrap_or_default());
                g.normals.push(normals[t * 3 + k]);
            }
        }
        triangles += tris.len();
    }
    if triangles == 0 {
        return Err(LoadError::whole(&name, format!("has {} faces but no triangles to draw", checked.faces)));
    }
    groups.retain(|g| !g.positions.is_empty());
    normalize_into_unit_sphere(&mut groups);
    Ok(Model { name, materials: mats, groups, triangles, computed_normals: computed })
}

/// Moves the model's bounding-box centre to the origin and scales it so its farthest point
/// is at distance 1.
fn normalize_into_unit_sphere(groups: &mut [Group]) {
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for p in groups.iter().flat_map(|g| g.positions.iter()) {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let c = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0, (lo[2] + hi[2]) / 2.0];
    let r = groups
        .iter()
        .flat_map(|g| g.positions.iter())
        .map(|p| ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + (p[2] - c[2]).powi(2)).sqrt())
        .fold(0.0f32, f32::max);
    let s = if r > 0.0 && r.is_finite() { 1.0 / r } else { 1.0 };
    for p in groups.iter_mut().flat_map(|g| g.positions.iter_mut()) {
        *p = [(p[0] - c[0]) * s, (p[1] - c[1]) * s, (p[2] - c[2]) * s];
    }
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f64; 3] {
    [(a[0] - b[0]) as f64, (a[1] - b[1]) as f64, (a[2] - b[2]) as f64]
}
fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn unit(a: [f64; 3]) -> [f64; 3] {
    let l = dot(a, a).sqrt();
    if l > 0.0 && l.is_finite() {
        [a[0] / l, a[1] / l, a[2] / l]
    } else {
        [0.0; 3]
    }
}

/// Smooth normals, one per triangle corner: the angle-weighted mean of the face normals of the
/// triangles around the corner's position (positions equal in value count as one) whose
/// normal is within `crease_deg` of this triangle's. 0 gives flat faces, 180 smooths all.
pub fn smooth_normals(pos: &[[f32; 3]], tris: &[[u32; 3]], crease_deg: f32) -> Vec<[f32; 3]> {
    use std::collections::HashMap;
    let get = |i: u32| pos.get(i as usize).copied().unwrap_or_default();
    // Weld positions by value.
    let mut weld: HashMap<[u32; 3], u32> = HashMap::with_capacity(pos.len());
    let ids: Vec<u32> = pos
        .iter()
        .map(|p| {
            let key = [p[0].to_bits(), p[1].to_bits(), p[2].to_bits()];
            let next = weld.len() as u32;
            *weld.entry(key).or_insert(next)
        })
        .collect();
    let id = |i: u32| ids.get(i as usize).copied().unwrap_or(0) as usize;
    let face: Vec<[f64; 3]> =
        tris.iter().map(|t| unit(cross(sub(get(t[1]), get(t[0])), sub(get(t[2]), get(t[0]))))).collect();
    // Angle of each triangle at each corner.
    let angle = |t: &[u32; 3], k: usize| {
        let (a, b, c) = (get(t[k]), get(t[(k + 1) % 3]), get(t[(k + 2) % 3]));
        let (u, v) = (unit(sub(b, a)), unit(sub(c, a)));
        dot(u, v).clamp(-1.0, 1.0).acos()
    };
    // Triangles around each welded position (compressed rows).
    let n = weld.len();
    let mut start = vec![0usize; n + 1];
    for t in tris {
        for &i in t {
            start[id(i) + 1] += 1;
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut around = vec![(0u32, 0u8); start[n]];
    for (ti, t) in tris.iter().enumerate() {
        for (k, &i) in t.iter().enumerate() {
            around[fill[id(i)]] = (ti as u32, k as u8);
            fill[id(i)] += 1;
        }
    }
    let cos_crease = (crease_deg.clamp(0.0, 180.0) as f64).to_radians().cos() - 1e-6;
    let mut out = Vec::with_capacity(tris.len() * 3);
    for (ti, t) in tris.iter().enumerate() {
        for &i in t {
            let p = id(i);
            let mut s = [0.0f64; 3];
            for &(u, k) in &around[start[p]..start[p + 1]] {
                let fu = face[u as usize];
                if u as usize == ti || dot(fu, face[ti]) >= cos_crease {
                    let w = angle(&tris[u as usize], k as usize);
                    s = [s[0] + w * fu[0], s[1] + w * fu[1], s[2] + w * fu[2]];
                }
            }
            let mut nrm = unit(s);
            if nrm == [0.0; 3] {
                nrm = if face[ti] == [0.0; 3] { [0.0, 0.0, 1.0] } else { face[ti] };
            }
            out.push([nrm[0] as f32, nrm[1] as f32, nrm[2] as f32]);
        }
    }
    out
}

/// The built-in model of `celgl view`: a (2,3) torus knot, a tube around the curve
/// ((2 + cos 3t) cos 2t, (2 + cos 3t) sin 2t, sin 3t), in stripes of two materials, with no
/// normals (the viewer computes them). Returns the OBJ and MTL texts that
/// `src/launcher/models/knot.{obj,mtl}` hold.
pub fn torus_knot() -> (String, String) {
    const ALONG: usize = 144;
    const AROUND: usize = 12;
    const STRIPES: usize = 8;
    const TUBE: f64 = 0.42;
    use std::f64::consts::TAU;
    use std::fmt::Write;
    let curve = |t: f64| {
        let r = 2.0 + (3.0 * t).cos();
        [r * (2.0 * t).cos(), r * (2.0 * t).sin(), (3.0 * t).sin()]
    };
    let mut obj = String::from(
        "# celgl view's built-in model: a (2,3) torus knot, written by celgl_launcher::model::torus_knot\n\
         # (cargo test -p celgl-launcher --lib checks this file is its output). No normals: the\n\
         # viewer computes smooth ones.\nmtllib knot.mtl\no knot\n",
    );
    let d = 1e-3;
    for i in 0..ALONG {
        let t = TAU * i as f64 / ALONG as f64;
        let (c, a, b) = (curve(t), curve(t - d), curve(t + d));
        let tangent = unit([b[0] - a[0], b[1] - a[1], b[2] - a[2]]);
        let bend = [a[0] + b[0] - 2.0 * c[0], a[1] + b[1] - 2.0 * c[1], a[2] + b[2] - 2.0 * c[2]];
        let binormal = unit(cross(tangent, bend));
        let normal = cross(binormal, tangent);
        for j in 0..AROUND {
            let phi = TAU * j as f64 / AROUND as f64;
            let (cs, sn) = (phi.cos() * TUBE, phi.sin() * TUBE);
            let p = [0, 1, 2].map(|k| c[k] + cs * normal[k] + sn * binormal[k]);
            let _ = writeln!(obj, "v {:.4} {:.4} {:.4}", p[0], p[1], p[2]);
        }
    }
    let v = |i: usize, j: usize| (i % ALONG) * AROUND + (j % AROUND) + 1;
    let mut current = usize::MAX;
    for i in 0..ALONG {
        let stripe = (i * STRIPES / ALONG) % 2;
        if stripe != current {
            current = stripe;
            let _ = writeln!(obj, "usemtl {}", ["amber", "teal"][stripe]);
        }
        for j in 0..AROUND {
            // Counter-clockwise seen from outside the tube.
            let _ = writeln!(obj, "f {} {} {} {}", v(i, j), v(i, j + 1), v(i + 1, j + 1), v(i + 1, j));
        }
    }
    let mtl = "# celgl view's built-in model's materials\n\
               newmtl amber\nKa 0.76 0.44 0.1\nKd 0.95 0.55 0.12\nKs 0.3 0.3 0.3\nNs 24\n\n\
               newmtl teal\nKa 0.08 0.52 0.56\nKd 0.1 0.65 0.7\nKs 0.3 0.3 0.3\nNs 24\n"
        .to_string();
    (obj, mtl)
}

/// The shipped copy of the built-in model.
pub const KNOT_OBJ: &str = include_str!("../models/knot.obj");
pub const KNOT_MTL: &str = include_str!("../models/knot.mtl");

/// The built-in model as a source.
pub fn builtin() -> Source<'static> {
    Source::Memory { name: "knot.obj (built in)", obj: KNOT_OBJ, mtl: &[("knot.mtl", KNOT_MTL)] }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh folder with the given files in it.
    fn folder(name: &str, files: &[(&str, &[u8])]) -> PathBuf {
        let d = std::env::temp_dir().join(format!("celgl-model-test-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        for (n, t) in files {
            std::fs::write(d.join(n), t).unwrap();
        }
        d
    }

    fn load_file(name: &str, files: &[(&str, &[u8])]) -> Result<Model, LoadError> {
        let d = folder(name, files);
        load(&Source::File(&d.join(files[0].0)), 60.0, false)
    }

    /// Asserts the error names `file` (its last component) and `line`, and says `words`.
    fn assert_err(r: Result<Model, LoadError>, file: &str, line: Option<usize>, words: &[&str]) {
        let e = r.expect_err("expected an error");
        assert!(e.file.ends_with(file), "file {:?} should end with {file}: {e}", e.file);
        assert_eq!(e.line, line, "{e}");
        let text = e.to_string();
        assert_eq!(text.lines().count(), 1, "one line: {text:?}");
        for w in words {
            assert!(text.contains(w), "{w:?} missing from {text:?}");
        }
    }

    const TRI: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

    #[test]
    fn a_good_triangle_loads_with_a_computed_normal() {
        let m = load_file("good", &[("t.obj", TRI.as_bytes())]).unwrap();
        assert_eq!(m.triangles, 1);
        assert_eq!(m.computed_normals, 1);
        // Counter-clockwise in the xy plane: +z.
        for n in &m.groups[0].normals {
            assert_eq!(*n, [0.0, 0.0, 1.0]);
        }
        // Scaled into the unit sphere: the farthest corner at distance 1.
        let r =
            m.groups[0].positions.iter().map(|p| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt()).fold(0.0, f32::max);
        assert!((r - 1.0).abs() < 1e-6, "{r}");
    }

    #[test]
    fn normals_in_the_file_are_used_as_given() {
        // Deliberately not the face normal (+z): the file's normals must win, per corner.
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 1 0\nvn 1 0 0\nf 1//1 2//2 3//1\n";
        let m = load_file("vn", &[("n.obj", obj.as_bytes())]).unwrap();
        assert_eq!(m.computed_normals, 0);
        assert_eq!(m.groups[0].normals, [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]);
        // Where some corners lack one, all normals are computed (tobj would hand the missing
        // ones the previous corner's).
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 1 0\nf 1//1 2//1 3//1\nf 1 3 2\n";
        let m = load_file("vn-partial", &[("n.obj", obj.as_bytes())]).unwrap();
        assert_eq!(m.computed_normals, 2, "{:?}", m.groups[0].normals);
    }

    #[test]
    fn a_missing_file_is_named() {
        let d = folder("missing", &[]);
        assert_err(load(&Source::File(&d.join("nope.obj")), 60.0, false), "nope.obj", None, &["no such file"]);
    }

    #[test]
    fn an_empty_file_is_refused() {
        assert_err(load_file("empty", &[("e.obj", b"")]), "e.obj", None, &["empty"]);
        assert_err(load_file("blank", &[("b.obj", b"  \n\n")]), "b.obj", None, &["empty"]);
        assert_err(load_file("nofaces", &[("n.obj", b"# only vertices\nv 0 0 0\n")]), "n.obj", None, &["no faces"]);
    }

    #[test]
    fn a_truncated_file_names_the_cut_line() {
        // Cut in the middle of a vertex line and in the middle of a face line.
        let cut = &TRI[..TRI.find("v 0 1").unwrap() + 5];
        assert_err(load_file("trunc-v", &[("t.obj", cut.as_bytes())]), "t.obj", Some(3), &["vertex needs 3 numbers"]);
        assert_err(
            load_file("trunc-f", &[("t.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2")]),
            "t.obj",
            Some(4),
            &["at least 3"],
        );
        assert_err(
            load_file("trunc-n", &[("t.obj", b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0")]),
            "t.obj",
            Some(4),
            &["normal needs 3"],
        );
    }

    #[test]
    fn a_non_number_names_its_line() {
        let obj = "v 0 0 0\nv 1 zero 0\nv 0 1 0\nf 1 2 3\n";
        assert_err(load_file("nan", &[("n.obj", obj.as_bytes())]), "n.obj", Some(2), &["'zero' is not a number"]);
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 x\nf 1//1 2//1 3//1\n";
        assert_err(load_file("nan-vn", &[("n.obj", obj.as_bytes())]), "n.obj", Some(4), &["normal", "'x'"]);
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 two 3\n";
        assert_err(load_file("nan-f", &[("n.obj", obj.as_bytes())]), "n.obj", Some(4), &["'two'"]);
        assert_err(load_file("utf8", &[("u.obj", b"v 0 0 0\nv \xff 0 0\n")]), "u.obj", Some(2), &["UTF-8"]);
    }

    #[test]
    fn face_indices_out_of_range_name_their_line() {
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n";
        assert_err(
            load_file("oob", &[("o.obj", obj.as_bytes())]),
            "o.obj",
            Some(4),
            &["index 4 is out of range", "3 vertices"],
        );
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n";
        assert_err(load_file("oob-neg", &[("o.obj", obj.as_bytes())]), "o.obj", Some(4), &["index -4"]);
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n";
        assert_err(load_file("oob-zero", &[("o.obj", obj.as_bytes())]), "o.obj", Some(4), &["index 0"]);
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//2 3//1\n";
        assert_err(
            load_file("oob-vn", &[("o.obj", obj.as_bytes())]),
            "o.obj",
            Some(5),
            &["normal index 2", "1 normal defined"],
        );
        // A forward reference (a vertex defined after the face) is out of range too.
        let obj = "v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n";
        assert_err(load_file("oob-fwd", &[("o.obj", obj.as_bytes())]), "o.obj", Some(3), &["index 3"]);
    }

    #[test]
    fn a_missing_mtl_names_the_obj_line_and_the_mtl() {
        let obj = format!("# comment\nmtllib gone.mtl\n{TRI}");
        assert_err(load_file("nomtl", &[("m.obj", obj.as_bytes())]), "m.obj", Some(2), &["gone.mtl", "cannot be read"]);
    }

    #[test]
    fn a_malformed_mtl_names_its_own_line() {
        let obj = format!("mtllib bad.mtl\nusemtl red\n{TRI}");
        // Kd with two numbers makes tobj 4.0 panic (unwrap in parse_float3): caught by the check.
        let mtl = b"newmtl red\nKa 0.1 0.1 0.1\nKd 0.5 0.5\n";
        assert_err(
            load_file("badmtl", &[("m.obj", obj.as_bytes()), ("bad.mtl", mtl)]),
            "bad.mtl",
            Some(3),
            &["Kd needs 3 numbers"],
        );
        let mtl = b"newmtl red\nNs shiny\n";
        assert_err(
            load_file("badmtl-ns", &[("m.obj", obj.as_bytes()), ("bad.mtl", mtl)]),
            "bad.mtl",
            Some(2),
            &["'shiny'"],
        );
        let mtl = b"newmtl\n";
        assert_err(
            load_file("badmtl-name", &[("m.obj", obj.as_bytes()), ("bad.mtl", mtl)]),
            "bad.mtl",
            Some(1),
            &["name"],
        );
    }

    #[test]
    fn mtl_materials_become_gl_material_colours() {
        let obj = format!("mtllib c.mtl\nusemtl red\n{TRI}usemtl blue\nf 3 2 1\nusemtl none\nf 1 3 2\n");
        let mtl = b"newmtl red\nKa 0.1 0 0\nKd 0.9 0.1 0.1\nKs 1 1 1\nNs 500\nd 0.5\nnewmtl blue\nKd 0 0 1.5\n";
        let m = load_file("colours", &[("m.obj", obj.as_bytes()), ("c.mtl", mtl)]).unwrap();
        assert_eq!(m.triangles, 3);
        let red = &m.materials[m.groups[0].material];
        assert_eq!(red.name, "red");
        assert_eq!(red.ambient, [0.1, 0.0, 0.0, 0.5]);
        assert_eq!(red.diffuse, [0.9, 0.1, 0.1, 0.5]);
        assert_eq!(red.specular, [1.0, 1.0, 1.0, 0.5]);
        assert_eq!(red.shininess, 128.0, "Ns clamped to GL's 0..128");
        let blue = &m.materials[m.groups[1].material];
        assert_eq!((blue.name.as_str(), blue.diffuse), ("blue", [0.0, 0.0, 1.0, 1.0]));
        assert_eq!(blue.ambient, Material::gl_default().ambient, "absent Ka: GL's default");
        // An unknown material name: GL's default material.
        assert_eq!(m.materials[m.groups[2].material], Material::gl_default());
    }

    /// A unit cube, 12 triangles, no normals.
    fn cube() -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
        let pos: Vec<[f32; 3]> =
            (0..8).map(|i| [(i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32]).collect();
        // Each face as a quad, counter-clockwise seen from outside.
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let tris = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
        (pos, tris)
    }

    #[test]
    fn below_the_crease_angle_a_cube_keeps_flat_faces() {
        let (pos, tris) = cube();
        let n = smooth_normals(&pos, &tris, 60.0);
        for (t, tri) in tris.iter().enumerate() {
            let f = unit(cross(
                sub(pos[tri[1] as usize], pos[tri[0] as usize]),
                sub(pos[tri[2] as usize], pos[tri[0] as usize]),
            ));
            for k in 0..3 {
                // The face normal is axis-aligned: exactly its face's.
                assert_eq!(n[t * 3 + k], [f[0] as f32, f[1] as f32, f[2] as f32], "triangle {t}");
            }
        }
    }

    #[test]
    fn above_the_crease_angle_a_cube_corner_gets_the_diagonal() {
        let (pos, tris) = cube();
        let n = smooth_normals(&pos, &tris, 180.0);
        // Angle weighting: each of the three faces at a corner contributes 90 degrees, however
        // its quad is split, so the normal is the diagonal away from the centre.
        for (t, tri) in tris.iter().enumerate() {
            for k in 0..3 {
                let p = pos[tri[k] as usize];
                let want = [p[0] - 0.5, p[1] - 0.5, p[2] - 0.5].map(|c| c * 2.0 / 3f32.sqrt());
                for c in 0..3 {
                    assert!((n[t * 3 + k][c] - want[c]).abs() < 1e-6, "{t}/{k}: {:?} vs {want:?}", n[t * 3 + k]);
                }
            }
        }
    }

    #[test]
    fn split_positions_of_equal_value_are_smoothed_as_one() {
        // Two triangles folded by 30 degrees along the x axis that share no index.
        let a = 30f32.to_radians();
        let pos = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0],
            [0.0, -a.cos(), a.sin()],
            [1.0, 0.0, 0.0],
        ];
        let tris = vec![[0, 1, 2], [3, 4, 5]];
        let smooth = smooth_normals(&pos, &tris, 60.0);
        let flat = smooth_normals(&pos, &tris, 20.0);
        // On the shared edge the smooth normal is the bisector (equal angles at both ends),
        // tilted by 15 degrees from +z; below the crease each face keeps its own.
        let bisect = [0.0, 15f32.to_radians().sin(), 15f32.to_radians().cos()];
        for c in 0..3 {
            assert!((smooth[0][c] - bisect[c]).abs() < 1e-5, "{:?}", smooth[0]);
            assert!((smooth[3][c] - bisect[c]).abs() < 1e-5, "{:?}", smooth[3]);
        }
        assert_eq!(flat[0], [0.0, 0.0, 1.0]);
    }

    #[test]
    fn the_shipped_model_is_the_generators_output_and_loads() {
        let (obj, mtl) = torus_knot();
        if std::env::var_os("CELGL_WRITE_MODEL").is_some() {
            let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
            std::fs::write(dir.join("knot.obj"), &obj).unwrap();
            std::fs::write(dir.join("knot.mtl"), &mtl).unwrap();
        }
        assert!(
            KNOT_OBJ == obj && KNOT_MTL == mtl,
            "models/knot.* differ from torus_knot(): rerun with CELGL_WRITE_MODEL=1"
        );
        let m = load(&builtin(), 60.0, false).unwrap();
        assert_eq!(m.triangles, 144 * 12 * 2);
        assert_eq!(m.computed_normals, m.triangles);
        assert_eq!(m.groups.len(), 2, "two materials");
        // Faces wound counter-clockwise from outside: the signed volume of a closed surface,
        // the sum of (centroid . face normal) * area / 3, is positive (it is negative when the
        // winding is inside out, and then GL lights the tube from behind).
        let volume: f64 = m
            .groups
            .iter()
            .flat_map(|g| g.positions.chunks_exact(3))
            .map(|p| {
                let c = [0, 1, 2].map(|k| (p[0][k] + p[1][k] + p[2][k]) as f64 / 3.0);
                dot(c, cross(sub(p[1], p[0]), sub(p[2], p[0]))) / 6.0
            })
            .sum();
        assert!(volume > 0.0, "signed volume {volume}: faces wound inside out");
        // Every smooth normal agrees with its face's (a sign error would flip them all).
        for g in &m.groups {
            for t in 0..g.positions.len() / 3 {
                let p = &g.positions[t * 3..t * 3 + 3];
                let f = unit(cross(sub(p[1], p[0]), sub(p[2], p[0])));
                for k in 0..3 {
                    let n = g.normals[t * 3 + k];
                    assert!(dot(f, [n[0] as f64, n[1] as f64, n[2] as f64]) > 0.5, "normal {n:?} vs face {f:?}");
                }
            }
        }
    }
}
