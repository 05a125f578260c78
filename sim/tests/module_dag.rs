//! The modules of each crate of the workspace form a DAG (issue 12): no
//! module uses, directly or through others, a module that uses it.
//!
//! A module uses another when its source names an item of it: a `use` tree
//! or a path in code, starting with `crate::`, `super::`, `self::` or the
//! name of a child module (other paths lead outside the crate). A path
//! through a re-export (`pub use x::Item` in a parent) counts as a use of
//! the module the item comes from, so a facade `mod.rs` that only declares
//! and re-exports its children is not part of any cycle; `mod x;` itself is
//! not a use. Each inline module (`mod tests { .. }`) is a module of its
//! own. Comments, strings and macro fragments (`$crate`) are skipped.
//!
//! The parser reads Rust source as tokens, not as a syntax tree; it is
//! checked on inline fixtures below.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Ident(String),
    PathSep,
    Punct(char),
}

/// Tokens of a source (identifiers, `::`, punctuation), with their lines.
fn tokens(src: &str) -> Vec<(Tok, usize)> {
    let c: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let (mut i, mut line) = (0, 1);
    let bump = |ch: char, line: &mut usize| {
        if ch == '\n' {
            *line += 1
        }
    };
    while i < c.len() {
        let ch = c[i];
        if ch == '/' && c.get(i + 1) == Some(&'/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if ch == '/' && c.get(i + 1) == Some(&'*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    bump(c[i], &mut line);
                    i += 1;
                }
            }
        } else if ch == '"' || ((ch == 'r' || ch == 'b') && raw_string_start(&c, i).is_some()) {
            i = skip_string(&c, i, &mut line);
        } else if ch == '\'' {
            // a char literal ('a', '\n', '\u{..}') or a lifetime ('a)
            if c.get(i + 1) == Some(&'\\') {
                i += 2;
                while i < c.len() && c[i] != '\'' {
                    i += 1;
                }
                i += 1;
            } else if c.get(i + 2) == Some(&'\'') {
                i += 3;
            } else {
                i += 1;
                while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                    i += 1;
                }
            }
        } else if ch.is_alphabetic() || ch == '_' {
            let s = i;
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            let word: String = c[s..i].iter().collect();
            let word = word.strip_prefix("r#").unwrap_or(&word).to_string();
            // `$crate` (macro fragments) is not a path of this module
            let after_dollar = s > 0 && c[s - 1] == '$';
            if !after_dollar {
                out.push((Tok::Ident(word), line));
            }
        } else if ch.is_ascii_digit() {
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_' || c[i] == '.') {
                if c[i] == '.' && !c.get(i + 1).is_some_and(|d| d.is_ascii_digit()) {
                    break;
                }
                i += 1;
            }
        } else if ch == ':' && c.get(i + 1) == Some(&':') {
            out.push((Tok::PathSep, line));
            i += 2;
        } else {
            bump(ch, &mut line);
            if !ch.is_whitespace() {
                out.push((Tok::Punct(ch), line));
            }
            i += 1;
        }
    }
    out
}

/// If a raw (or byte) string starts at `i` (`r"`, `r#"`, `b"`, `br#"`), the
/// number of `#`s.
fn raw_string_start(c: &[char], i: usize) -> Option<usize> {
    if i > 0 && (c[i - 1].is_alphanumeric() || c[i - 1] == '_') {
        return None;
    }
    let mut j = i;
    if c[j] == 'b' {
        j += 1;
        if c.get(j) == Some(&'"') {
            return Some(0);
        }
    }
    if c.get(j) != Some(&'r') {
        return None;
    }
    j += 1;
    let mut hashes = 0;
    while c.get(j) == Some(&'#') {
        hashes += 1;
        j += 1;
    }
    (c.get(j) == Some(&'"')).then_some(hashes)
}

/// Skips a string literal starting at `i`; returns the index after it.
fn skip_string(c: &[char], mut i: usize, line: &mut usize) -> usize {
    let raw = if c[i] == '"' {
        None
    } else {
        raw_string_start(c, i)
    };
    while c[i] != '"' {
        i += 1;
    }
    i += 1;
    let is_raw = raw.is_some() && (c[i - 2] == 'r' || c[i - 2] == '#');
    let hashes = raw.unwrap_or(0);
    while i < c.len() {
        if c[i] == '\n' {
            *line += 1;
        }
        if !is_raw && c[i] == '\\' {
            i += 2;
            continue;
        }
        if c[i] == '"' && (0..hashes).all(|k| c.get(i + 1 + k) == Some(&'#')) {
            return i + 1 + hashes;
        }
        i += 1;
    }
    i
}

/// One module: its path from the crate root, where it is, what it says.
#[derive(Debug, Default)]
struct Module {
    /// File and first line (for messages).
    place: String,
    /// Child modules (declared here, in a file or inline).
    children: BTreeSet<String>,
    /// Items defined here (fn, struct, enum, trait, type, const, static, macro).
    items: BTreeSet<String>,
    /// Re-exports: name -> the full path it names (`pub use a::b::C` -> C).
    reexports: BTreeMap<String, Vec<String>>,
    /// Glob re-exports (`pub use a::*`): the module paths.
    globs: Vec<Vec<String>>,
    /// Paths this module names, relative as written, with their line.
    paths: Vec<(Vec<String>, usize)>,
    /// Re-exported paths (top-level `pub use`), with the local name and line:
    /// a use only where the module's own code names them.
    reexported: Vec<(Vec<String>, String, usize)>,
    /// Identifiers of the module's code (outside `use` items).
    idents: BTreeSet<String>,
    /// The module whose file holds this one (itself unless inline).
    file_module: Vec<String>,
}

type Crate = BTreeMap<Vec<String>, Module>;

/// Loads the module tree of the crate whose root file is `root` (lib.rs or
/// main.rs), following `mod x;` declarations.
fn load_crate(root: &Path) -> Crate {
    let mut krate = Crate::new();
    load_file(root, Vec::new(), true, &mut krate);
    krate
}

fn load_file(file: &Path, path: Vec<String>, dir_owner: bool, krate: &mut Crate) {
    let shown = file
        .canonicalize()
        .ok()
        .and_then(|f| {
            let ws = workspace().canonicalize().ok()?;
            f.strip_prefix(ws).ok().map(Path::to_path_buf)
        })
        .unwrap_or_else(|| file.to_path_buf());
    let src = fs::read_to_string(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let toks = tokens(&src);
    let dir = if dir_owner {
        file.parent().unwrap().to_path_buf()
    } else {
        file.with_extension("")
    };
    let mut files = Vec::new();
    parse_module(
        &toks,
        &mut 0,
        (path.clone(), path),
        &shown.display().to_string(),
        &dir,
        &mut files,
        krate,
    );
    for (child_file, child_path, owner) in files {
        load_file(&child_file, child_path, owner, krate);
    }
}

/// Parses one module's tokens (until its closing brace or the end).
fn parse_module(
    t: &[(Tok, usize)],
    i: &mut usize,
    (path, file_module): (Vec<String>, Vec<String>),
    file: &str,
    dir: &Path,
    files: &mut Vec<(PathBuf, Vec<String>, bool)>,
    krate: &mut Crate,
) {
    let mut m = Module {
        place: format!("{file}:{}", t.get(*i).map_or(1, |x| x.1)),
        file_module: file_module.clone(),
        ..Default::default()
    };
    let ident = |k: usize| match t.get(k) {
        Some((Tok::Ident(s), _)) => Some(s.as_str()),
        _ => None,
    };
    let punct = |k: usize, p: char| matches!(t.get(k), Some((Tok::Punct(q), _)) if *q == p);
    let mut depth = 0usize;
    while *i < t.len() {
        let k = *i;
        match &t[k].0 {
            Tok::Punct('{') => depth += 1,
            Tok::Punct('}') => {
                if depth == 0 {
                    *i += 1;
                    break;
                }
                depth -= 1;
            }
            Tok::Ident(w) if w == "mod" && ident(k + 1).is_some() => {
                let name = ident(k + 1).unwrap().to_string();
                if depth == 0 {
                    m.children.insert(name.clone());
                }
                let mut child = path.clone();
                child.push(name.clone());
                if punct(k + 2, ';') {
                    let flat = dir.join(format!("{name}.rs"));
                    let nested = dir.join(&name).join("mod.rs");
                    if flat.exists() {
                        files.push((flat, child, false));
                    } else if nested.exists() {
                        files.push((nested, child, true));
                    } else {
                        panic!("{file}: module `{name}` has no file");
                    }
                    *i = k + 3;
                    continue;
                }
                if punct(k + 2, '{') {
                    *i = k + 3;
                    let fm = file_module.clone();
                    parse_module(t, i, (child, fm), file, &dir.join(&name), files, krate);
                    continue;
                }
            }
            Tok::Ident(w) if w == "use" => {
                let public = k > 0
                    && (ident(k - 1) == Some("pub")
                        || (punct(k - 1, ')') && ident(k - 4) == Some("pub")));
                *i = k + 1;
                if matches!(t.get(*i), Some((Tok::PathSep, _))) {
                    *i += 1;
                }
                let line = t[k].1;
                let mut leaves = Vec::new();
                use_tree(t, i, Vec::new(), &mut leaves);
                for (p, alias) in leaves {
                    if depth == 0 && public {
                        let local = alias.or_else(|| p.last().cloned()).unwrap_or_default();
                        if local == "*" {
                            m.globs.push(p.clone());
                        } else {
                            m.reexports.insert(local.clone(), p.clone());
                        }
                        m.reexported.push((p, local, line));
                    } else {
                        m.paths.push((p, line));
                    }
                }
                continue;
            }
            Tok::Ident(w)
                if depth == 0
                    && matches!(
                        w.as_str(),
                        "fn" | "struct" | "enum" | "trait" | "type" | "const" | "static" | "union"
                    ) =>
            {
                if let Some(n) = ident(k + 1) {
                    m.items.insert(n.to_string());
                }
            }
            Tok::Ident(w) if w == "macro_rules" && punct(k + 1, '!') => {
                if let Some(n) = ident(k + 2) {
                    m.items.insert(n.to_string());
                }
            }
            Tok::Ident(w)
                if matches!(t.get(k + 1), Some((Tok::PathSep, _)))
                    && !matches!(t.get(k.wrapping_sub(1)), Some((Tok::PathSep, _))) =>
            {
                let mut p = vec![w.clone()];
                let mut j = k + 1;
                while matches!(t.get(j), Some((Tok::PathSep, _))) {
                    match ident(j + 1) {
                        Some(s) => p.push(s.to_string()),
                        None => break,
                    }
                    j += 2;
                }
                m.paths.push((p, t[k].1));
                *i = j;
                continue;
            }
            _ => {}
        }
        if let Tok::Ident(w) = &t[k].0 {
            m.idents.insert(w.clone());
        }
        *i += 1;
    }
    krate.insert(path, m);
}

/// Expands a `use` tree into its leaf paths, each with its alias (`*` for a
/// glob). Stops after the tree (at `;`, `,` or `}`).
fn use_tree(
    t: &[(Tok, usize)],
    i: &mut usize,
    mut prefix: Vec<String>,
    out: &mut Vec<(Vec<String>, Option<String>)>,
) {
    loop {
        match t.get(*i).map(|x| &x.0) {
            Some(Tok::Ident(s)) if s == "as" => {
                *i += 1;
                let alias = match t.get(*i) {
                    Some((Tok::Ident(a), _)) => a.clone(),
                    _ => "_".into(),
                };
                *i += 1;
                out.push((prefix, Some(alias)));
                return;
            }
            Some(Tok::Ident(s)) => {
                if s == "self" && !prefix.is_empty() {
                    // `a::{self}` names `a`
                } else {
                    prefix.push(s.clone());
                }
                *i += 1;
            }
            Some(Tok::PathSep) => *i += 1,
            Some(Tok::Punct('*')) => {
                *i += 1;
                out.push((prefix, Some("*".into())));
                return;
            }
            Some(Tok::Punct('{')) => {
                *i += 1;
                loop {
                    use_tree(t, i, prefix.clone(), out);
                    match t.get(*i).map(|x| &x.0) {
                        Some(Tok::Punct(',')) => *i += 1,
                        _ => break,
                    }
                    if matches!(t.get(*i), Some((Tok::Punct('}'), _))) {
                        break;
                    }
                }
                *i += 1; // the closing brace
                return;
            }
            _ => {
                if !prefix.is_empty() {
                    out.push((prefix, None));
                }
                if matches!(t.get(*i), Some((Tok::Punct(';'), _))) {
                    *i += 1;
                }
                return;
            }
        }
    }
}

/// The absolute path (from the crate root) that `p`, written in module
/// `at`, names; `None` for a path outside the crate (std, a dependency).
fn absolute(krate: &Crate, at: &[String], p: &[String]) -> Option<Vec<String>> {
    let mut base: Vec<String> = at.to_vec();
    let mut rest = p;
    match p.first().map(String::as_str) {
        Some("crate") => {
            base.clear();
            rest = &p[1..];
        }
        Some("self") => rest = &p[1..],
        Some("super") => {
            while rest.first().map(String::as_str) == Some("super") {
                base.pop()?;
                rest = &rest[1..];
            }
        }
        Some(first) if krate[at].children.contains(first) => {}
        _ => return None,
    }
    base.extend(rest.iter().cloned());
    Some(base)
}

/// The module an absolute path leads to: its longest module prefix, through
/// re-exports to where the item is defined.
fn target(krate: &Crate, abs: &[String], hops: usize) -> Vec<String> {
    let mut n = abs.len();
    while !krate.contains_key(&abs[..n]) {
        n -= 1;
    }
    let module = abs[..n].to_vec();
    let Some(item) = abs.get(n) else {
        return module;
    };
    let m = &krate[&module];
    if hops > 16 || m.items.contains(item) {
        return module;
    }
    let follow = |p: &[String]| {
        absolute(krate, &module, p).map(|mut a| {
            a.extend(abs[n + 1..].iter().cloned());
            target(krate, &a, hops + 1)
        })
    };
    if let Some(r) = m.reexports.get(item) {
        if let Some(t) = follow(r) {
            return t;
        }
    }
    for g in &m.globs {
        if let Some(ga) = absolute(krate, &module, g) {
            if let Some(gm) = krate.get(&ga) {
                if gm.items.contains(item) || gm.reexports.contains_key(item) {
                    let mut p = g.clone();
                    p.push(item.clone());
                    if let Some(t) = follow(&p) {
                        return t;
                    }
                }
            }
        }
    }
    module
}

/// Every use of one file's module by another's (an inline module counts
/// as its file's): (from, to) -> the first line.
fn edges(krate: &Crate) -> BTreeMap<(Vec<String>, Vec<String>), usize> {
    let mut e = BTreeMap::new();
    for (at, m) in krate {
        // a re-export is a use where the module's own code names the item
        // (for a glob: any item of the module it re-exports)
        let named = |p: &Vec<String>, local: &String| {
            if local != "*" {
                return m.idents.contains(local);
            }
            absolute(krate, at, p)
                .and_then(|a| krate.get(&a))
                .is_some_and(|g| {
                    g.items
                        .iter()
                        .chain(g.reexports.keys())
                        .any(|x| m.idents.contains(x))
                })
        };
        let used = m
            .reexported
            .iter()
            .filter(|(p, local, _)| named(p, local))
            .map(|(p, _, line)| (p, line));
        for (p, line) in m.paths.iter().map(|(p, l)| (p, l)).chain(used) {
            let Some(abs) = absolute(krate, at, p) else {
                continue;
            };
            let to = &krate[&target(krate, &abs, 0)].file_module;
            if to != &m.file_module {
                e.entry((m.file_module.clone(), to.clone()))
                    .or_insert(*line);
            }
        }
    }
    e
}

fn name(p: &[String]) -> String {
    if p.is_empty() {
        "crate".into()
    } else {
        p.join("::")
    }
}

/// The cycles: each strongly connected component of more than one module,
/// with the uses inside it (`a -> b (file:line)`).
fn cycles(krate: &Crate) -> Vec<Vec<String>> {
    let e = edges(krate);
    let nodes: Vec<&Vec<String>> = krate
        .keys()
        .filter(|k| &krate[*k].file_module == *k)
        .collect();
    let index: BTreeMap<&Vec<String>, usize> =
        nodes.iter().enumerate().map(|(i, n)| (*n, i)).collect();
    let mut adj = vec![Vec::new(); nodes.len()];
    for (a, b) in e.keys() {
        adj[index[a]].push(index[b]);
    }
    // reachability closure (crates have tens of modules)
    let reach: Vec<BTreeSet<usize>> = (0..nodes.len())
        .map(|s| {
            let mut seen = BTreeSet::new();
            let mut stack = vec![s];
            while let Some(x) = stack.pop() {
                for &y in &adj[x] {
                    if seen.insert(y) {
                        stack.push(y);
                    }
                }
            }
            seen
        })
        .collect();
    let mut done = BTreeSet::new();
    let mut out = Vec::new();
    for s in 0..nodes.len() {
        if done.contains(&s) || !reach[s].contains(&s) {
            continue;
        }
        let comp: BTreeSet<usize> = (0..nodes.len())
            .filter(|&x| reach[s].contains(&x) && reach[x].contains(&s))
            .collect();
        done.extend(comp.iter().copied());
        let mut lines = Vec::new();
        for ((a, b), line) in &e {
            if comp.contains(&index[a]) && comp.contains(&index[b]) {
                let file = krate[a].place.rsplit_once(':').map_or("", |x| x.0);
                lines.push(format!("{} -> {} ({file}:{line})", name(a), name(b)));
            }
        }
        out.push(lines);
    }
    out
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The modules of a cycle (from its `a -> b (place)` lines).
fn members(cycle: &[String]) -> BTreeSet<String> {
    cycle
        .iter()
        .flat_map(|l| {
            let (a, rest) = l.split_once(" -> ").unwrap();
            [a.to_string(), rest.split(' ').next().unwrap().to_string()]
        })
        .collect()
}

/// The crate at `root` has exactly the `known` cycles (each given by its
/// modules): none when `known` is empty.
fn assert_cycles(root: &str, known: &[&[&str]]) {
    let krate = load_crate(&workspace().join(root));
    assert!(
        krate.len() > 3,
        "{root}: only {} modules found",
        krate.len()
    );
    let c = cycles(&krate);
    let found: BTreeSet<BTreeSet<String>> = c.iter().map(|l| members(l)).collect();
    let known: BTreeSet<BTreeSet<String>> = known
        .iter()
        .map(|k| k.iter().map(|s| s.to_string()).collect())
        .collect();
    let text: Vec<String> = c.iter().map(|l| l.join("\n  ")).collect();
    assert!(
        found == known,
        "{root}: the modules form {} cycle(s), expected {}:\n  {}",
        c.len(),
        known.len(),
        text.join("\n\n  ")
    );
}

fn assert_dag(root: &str) {
    assert_cycles(root, &[]);
}

#[test]
fn sim_modules_form_a_dag() {
    assert_dag("sim/src/lib.rs");
}

#[test]
fn oracles_modules_form_a_dag() {
    assert_dag("oracles/src/lib.rs");
}

#[test]
fn psps_modules_form_a_dag() {
    assert_dag("psps/src/lib.rs");
}

/// The root crate's modules form a DAG, as the other crates' do. The
/// cycles it had are gone: `sweep::merge` <-> `sweep::plot` (with
/// `sweep::summary`), `scan` <-> `scan::figure` (with `scan::result`), `run`
/// <-> `run_rice` <-> `rrd` (with `run::args`, `run::summary` and the
/// `Recorder`), the task's own (with `task::error` and `task::setup`), and
/// scan <-> sweep (with `sweep::batch`, and `parse_deltas`, `fingerprint_of`
/// in `sweep::grid`). A new cycle fails here.
#[test]
fn root_crate_has_no_cycles() {
    assert_cycles("src/lib.rs", &[]);
}

// ---- the checker on inline fixtures ------------------------------------

/// A crate from (file, source) pairs in a temporary folder.
fn fixture(name: &str, files: &[(&str, &str)]) -> Crate {
    let dir = std::env::temp_dir().join(format!("psps-module-dag-{name}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    for (f, src) in files {
        let p = dir.join(f);
        fs::create_dir_all(p.parent().unwrap()).unwrap();
        fs::write(p, src).unwrap();
    }
    let k = load_crate(&dir.join("lib.rs"));
    fs::remove_dir_all(&dir).unwrap();
    k
}

#[test]
fn checker_finds_a_cycle_through_use_and_inline_paths() {
    let k = fixture(
        "cycle",
        &[
            ("lib.rs", "pub mod a;\npub mod b;\nmod c;\n"),
            ("a.rs", "use crate::b::{self, B};\npub struct A;\n"),
            // an inline path, behind a comment and a string that name `a`
            (
                "b.rs",
                "// crate::a::A\npub struct B;\nfn f() -> &'static str { let _ = super::c::C; \"crate::a\" }\n",
            ),
            ("c.rs", "pub struct C(crate::a::A);\n"),
        ],
    );
    let c = cycles(&k);
    assert_eq!(c.len(), 1, "{c:?}");
    assert_eq!(
        c[0].iter()
            .map(|l| l.split(" (").next().unwrap())
            .collect::<Vec<_>>(),
        ["a -> b", "b -> c", "c -> a"]
    );
}

#[test]
fn checker_follows_re_exports_and_skips_facades() {
    // the facade re-exports `Low` from `low` (explicitly) and `High` (by a
    // glob); `low` names `High` through the facade: a use of `high`, which
    // uses `low` -> a cycle, found through both kinds of re-export
    let cyclic = fixture(
        "reexport",
        &[
            ("lib.rs", "pub mod m;\n"),
            (
                "m/mod.rs",
                "mod high;\nmod low;\npub use low::Low;\npub use high::*;\n",
            ),
            ("m/low.rs", "pub struct Low;\nfn f(_: super::High) {}\n"),
            ("m/high.rs", "use super::Low;\npub struct High(Low);\n"),
        ],
    );
    let c = cycles(&cyclic);
    assert_eq!(c.len(), 1, "{c:?}");
    assert!(
        c[0].iter().any(|l| l.starts_with("m::low -> m::high")),
        "{c:?}"
    );
    assert!(
        c[0].iter().any(|l| l.starts_with("m::high -> m::low")),
        "{c:?}"
    );
    // the same facade with `low` not using `high`: no cycle, though the
    // facade uses both and both name items through it
    let acyclic = fixture(
        "facade",
        &[
            ("lib.rs", "pub mod m;\nmod tests { use super::m::*; }\n"),
            (
                "m/mod.rs",
                "mod high;\nmod low;\npub use low::Low;\npub use high::*;\n",
            ),
            ("m/low.rs", "pub struct Low;\n"),
            ("m/high.rs", "use super::Low;\npub struct High(Low);\n"),
        ],
    );
    assert!(cycles(&acyclic).is_empty(), "{:?}", cycles(&acyclic));
    assert!(edges(&acyclic).contains_key(&(
        vec!["m".to_string(), "high".to_string()],
        vec!["m".to_string(), "low".to_string()]
    )));
}

#[test]
fn checker_counts_a_child_using_its_parent() {
    let k = fixture(
        "parent",
        &[
            ("lib.rs", "mod p;\n"),
            ("p/mod.rs", "mod q;\npub struct P;\nfn f() { q::g(); }\n"),
            ("p/q.rs", "pub fn g() { let _ = super::P; }\n"),
        ],
    );
    assert_eq!(cycles(&k).len(), 1, "{:?}", cycles(&k));
}
