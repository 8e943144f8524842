//! Issue 16 property test: the scene and campaign parsers and `status` never panic on hostile
//! input. Generated inputs are mutations of the ready scenes and campaigns in `campaigns/`
//! (keys deleted, values replaced by strings, huge, negative, non-finite numbers, arrays and
//! tables, text truncated or spliced) and generated campaign directories (random
//! `campaign.json` fields, part-file names and contents). The property: no panic, and either
//! `Ok` or an error with a non-empty message.
//!
//! Calls the library in-process (fast). Cases per property: 64 by default (a few seconds);
//! `AEROTETHER_FUZZ_CASES=N` for a long run (`PROPTEST_CASES` is honoured too).

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use aerotether::campaign::Campaign;
use aerotether::campaign::meta::{CampaignMeta, META_FILE};
use aerotether::campaign::status::status;
use aerotether::scene::{Scene, SceneSpec};
use aerotether::table::{ColumnSpec, DType, Table, Value, write_parquet};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

fn cases() -> u32 {
    std::env::var("AEROTETHER_FUZZ_CASES")
        .or_else(|_| std::env::var("PROPTEST_CASES"))
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(64)
}

fn runner() -> TestRunner {
    TestRunner::new(Config {
        cases: cases(),
        failure_persistence: None,
        ..Config::default()
    })
}

fn campaigns_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns")
}

/// The ready files: (path, text, is a scene).
fn corpus() -> Vec<(PathBuf, String, bool)> {
    let mut out = Vec::new();
    let mut dirs = vec![campaigns_dir()];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "toml") {
                let text = std::fs::read_to_string(&p).unwrap();
                let t: toml::Table = toml::from_str(&text).unwrap();
                let scene = t.contains_key("orbiter") && !t.contains_key("base");
                out.push((p, text, scene));
            }
        }
    }
    out.sort();
    out
}

/// Every key path of a tree (tables and array elements), as steps.
#[derive(Debug, Clone)]
enum Step {
    Key(String),
    Index(usize),
}

fn paths(v: &toml::Value, prefix: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    match v {
        toml::Value::Table(t) => {
            for (k, c) in t {
                prefix.push(Step::Key(k.clone()));
                out.push(prefix.clone());
                paths(c, prefix, out);
                prefix.pop();
            }
        }
        toml::Value::Array(a) => {
            for (i, c) in a.iter().enumerate() {
                prefix.push(Step::Index(i));
                out.push(prefix.clone());
                paths(c, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

/// A hostile replacement value.
fn hostile_value() -> impl Strategy<Value = toml::Value> {
    use toml::Value as V;
    let leaf = prop_oneof![
        Just(V::Float(f64::NAN)),
        Just(V::Float(f64::INFINITY)),
        Just(V::Float(f64::NEG_INFINITY)),
        Just(V::Float(1e308)),
        Just(V::Float(-1e308)),
        Just(V::Float(1e200)),
        Just(V::Float(1e-300)),
        Just(V::Float(5e-324)),
        Just(V::Float(-0.0)),
        Just(V::Float(12.5)),
        Just(V::Integer(i64::MAX)),
        Just(V::Integer(i64::MIN)),
        Just(V::Integer(-1)),
        Just(V::Integer(0)),
        Just(V::Integer(1)),
        Just(V::Integer(1 << 53)),
        (-1.0e7f64..1.0e7).prop_map(V::Float),
        (-1000i64..1000).prop_map(V::Integer),
        Just(V::Boolean(true)),
        Just(V::String(String::new())),
        Just(V::String("../../etc/passwd".into())),
        Just(V::String("/dev/zero".into())),
        Just(V::String("x".repeat(5000))),
        "[a-z._/ -]{0,20}".prop_map(V::String),
    ];
    leaf.prop_recursive(2, 8, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(toml::Value::Array),
            prop::collection::btree_map("[a-z_]{1,8}", inner, 0..3)
                .prop_map(|m| toml::Value::Table(m.into_iter().collect())),
        ]
    })
}

#[derive(Debug, Clone)]
enum Mutation {
    Delete(usize),
    Replace(usize, toml::Value),
    AddKey(usize, String, toml::Value),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        any::<usize>().prop_map(Mutation::Delete),
        (any::<usize>(), hostile_value()).prop_map(|(i, v)| Mutation::Replace(i, v)),
        (any::<usize>(), "[a-z_]{1,10}", hostile_value())
            .prop_map(|(i, k, v)| Mutation::AddKey(i, k, v)),
    ]
}

fn node_mut<'v>(root: &'v mut toml::Value, path: &[Step]) -> Option<&'v mut toml::Value> {
    let mut v = root;
    for s in path {
        v = match (s, v) {
            (Step::Key(k), toml::Value::Table(t)) => t.get_mut(k)?,
            (Step::Index(i), toml::Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some(v)
}

fn apply(root: &mut toml::Value, m: &Mutation) {
    let mut all = Vec::new();
    paths(root, &mut Vec::new(), &mut all);
    if all.is_empty() {
        return;
    }
    match m {
        Mutation::Delete(i) => {
            let p = &all[i % all.len()];
            let (last, parent) = p.split_last().unwrap();
            if let Some(parent) = node_mut(root, parent) {
                match (last, parent) {
                    (Step::Key(k), toml::Value::Table(t)) => {
                        t.remove(k);
                    }
                    (Step::Index(i), toml::Value::Array(a)) => {
                        a.remove(*i);
                    }
                    _ => {}
                }
            }
        }
        Mutation::Replace(i, v) => {
            if let Some(n) = node_mut(root, &all[i % all.len()]) {
                *n = v.clone();
            }
        }
        Mutation::AddKey(i, k, v) => {
            if let Some(toml::Value::Table(t)) = node_mut(root, &all[i % all.len()]) {
                t.insert(k.clone(), v.clone());
            } else if let toml::Value::Table(t) = root {
                t.insert(k.clone(), v.clone());
            }
        }
    }
}

/// A generated text: a ready file with mutations, serialised, then perhaps cut or spliced.
#[derive(Debug, Clone)]
struct Generated {
    file: usize,
    mutations: Vec<Mutation>,
    cut: Option<usize>,
    splice: Option<(usize, String)>,
}

fn generated() -> impl Strategy<Value = Generated> {
    (
        any::<usize>(),
        prop::collection::vec(mutation(), 0..5),
        prop::option::weighted(0.1, any::<usize>()),
        prop::option::weighted(0.1, (any::<usize>(), "[\\[\\]=\"{}.,a-z0-9 \n]{1,6}")),
    )
        .prop_map(|(file, mutations, cut, splice)| Generated {
            file,
            mutations,
            cut,
            splice,
        })
}

fn text_of(g: &Generated, files: &[(PathBuf, String, bool)]) -> (PathBuf, String) {
    let (path, text, _) = &files[g.file % files.len()];
    let mut root = toml::Value::Table(toml::from_str(text).unwrap());
    for m in &g.mutations {
        apply(&mut root, m);
    }
    let mut out = toml::to_string(&root).unwrap_or_else(|_| text.clone());
    if let Some(c) = g.cut {
        let mut at = c % (out.len() + 1);
        while !out.is_char_boundary(at) {
            at -= 1;
        }
        out.truncate(at);
    }
    if let Some((at, s)) = &g.splice {
        let mut at = at % (out.len() + 1);
        while !out.is_char_boundary(at) {
            at -= 1;
        }
        out.insert_str(at, s);
    }
    (path.clone(), out)
}

/// Runs `f`, failing the property on a panic or an empty error message.
fn no_panic<E: std::fmt::Display>(
    what: &str,
    input: &str,
    f: impl FnOnce() -> Result<(), E>,
) -> Result<(), TestCaseError> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => Ok(()),
        Ok(Err(e)) if !e.to_string().trim().is_empty() => Ok(()),
        Ok(Err(_)) => Err(TestCaseError::fail(format!(
            "{what}: empty error message for\n{input}"
        ))),
        Err(_) => Err(TestCaseError::fail(format!("{what}: panic for\n{input}"))),
    }
}

#[test]
fn issue16_fuzz_scene_parser() {
    let files: Vec<_> = corpus().into_iter().filter(|f| f.2).collect();
    assert!(files.len() >= 3, "ready scenes in campaigns/");
    runner()
        .run(&generated(), |g| {
            let (_, text) = text_of(&g, &files);
            no_panic("scene", &text, || {
                let spec = SceneSpec::from_toml_str(&text)?;
                Scene::build(&spec).map(|_| ())
            })
        })
        .unwrap();
}

#[test]
fn issue16_fuzz_campaign_parser() {
    let files: Vec<_> = corpus().into_iter().filter(|f| !f.2).collect();
    assert!(files.len() >= 3, "ready campaigns in campaigns/");
    runner()
        .run(&generated(), |g| {
            let (path, text) = text_of(&g, &files);
            no_panic("campaign", &text, || {
                // Sizing and target specs go through their own parsers.
                let t: Option<toml::Table> = toml::from_str(&text).ok();
                let has = |k: &str| t.as_ref().is_some_and(|t| t.contains_key(k));
                if has("sizing") {
                    aerotether::study::sizing::Sizing::from_text(&text, Some(&path)).map(|_| ())
                } else if has("target") {
                    aerotether::study::target::Target::from_text(&text, Some(&path)).map(|_| ())
                } else {
                    Campaign::from_text(&text, Some(&path)).map(|_| ())
                }
            })
        })
        .unwrap();
}

/// What a generated campaign directory holds.
#[derive(Debug, Clone)]
struct Dir {
    /// Replacements of campaign.json fields (field index, JSON value), or raw bytes.
    meta: Result<Vec<(usize, serde_json::Value)>, Vec<u8>>,
    /// Part files: (name template, numbers, content).
    parts: Vec<(usize, (u64, u64, u64), Content)>,
}

#[derive(Debug, Clone)]
enum Content {
    Bytes(Vec<u8>),
    Ids(Vec<u64>, bool),
    TruncatedIds(Vec<u64>, usize),
}

fn json_value() -> impl Strategy<Value = serde_json::Value> {
    use serde_json::json;
    prop_oneof![
        any::<u64>().prop_map(|n| json!(n)),
        (0u64..10).prop_map(|n| json!(n)),
        Just(json!(u64::MAX)),
        Just(json!(-1)),
        Just(json!(1.5)),
        Just(json!(null)),
        Just(json!("many")),
        Just(json!([])),
        Just(json!({})),
        "[a-f0-9]{0,64}".prop_map(|s| json!(s)),
    ]
}

fn numbers() -> impl Strategy<Value = u64> {
    prop_oneof![
        0u64..5,
        Just(u64::MAX),
        Just(100_000),
        Just(100_001),
        any::<u64>()
    ]
}

fn dir_strategy() -> impl Strategy<Value = Dir> {
    let meta = prop_oneof![
        4 => prop::collection::vec((any::<usize>(), json_value()), 0..3).prop_map(Ok),
        1 => prop::collection::vec(any::<u8>(), 0..64).prop_map(Err),
    ];
    let content = prop_oneof![
        prop::collection::vec(any::<u8>(), 0..64).prop_map(Content::Bytes),
        (prop::collection::vec(numbers(), 0..6), any::<bool>())
            .prop_map(|(ids, hash)| Content::Ids(ids, hash)),
        (prop::collection::vec(numbers(), 1..6), any::<usize>())
            .prop_map(|(ids, cut)| Content::TruncatedIds(ids, cut)),
    ];
    let part = (0usize..6, (numbers(), numbers(), numbers()), content);
    (meta, prop::collection::vec(part, 0..5)).prop_map(|(meta, parts)| Dir { meta, parts })
}

fn part_name(template: usize, (k, n, s): (u64, u64, u64)) -> String {
    match template {
        0 => format!("part-s{k:03}of{n:03}-{s:06}.parquet"),
        1 => format!("part-s{k:03}of{n:03}-{s:06}.parquet.tmp"),
        2 => format!("part-s{:03}of004-{:06}.parquet", k % 4, s % 100),
        3 => format!("part-{k}.parquet"),
        4 => format!("x{s}.parquet"),
        _ => format!("part-s000of001-{:06}.parquet", s % 1000),
    }
}

/// A part file holding `ids` as its run_id column, with `spec_hash` in its metadata.
fn write_ids(p: &Path, ids: &[u64], spec_hash: &str) {
    let mut t = Table::new(vec![ColumnSpec::new("run_id", DType::U64, "1", "")]);
    for id in ids {
        t.push_row(vec![Value::U64(*id)]);
    }
    write_parquet(p, &t, &[("spec_hash".to_string(), spec_hash.to_string())]).unwrap();
}

#[test]
fn issue16_fuzz_status_directories() {
    let spec = campaigns_dir().join("ci_small.toml");
    let c = Campaign::from_file(&spec).unwrap();
    let good = serde_json::to_value(CampaignMeta::of(&c)).unwrap();
    let fields: Vec<String> = good.as_object().unwrap().keys().cloned().collect();
    let hash = c.spec_hash().to_string();
    let tmp = tempfile::tempdir().unwrap();
    let k = std::sync::atomic::AtomicU64::new(0);
    runner()
        .run(&dir_strategy(), |d| {
            let n = k.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            let dir = tmp.path().join(format!("d{n}"));
            let runs = dir.join("runs");
            std::fs::create_dir_all(&runs).unwrap();
            match &d.meta {
                Ok(edits) => {
                    let mut m = good.clone();
                    for (i, v) in edits {
                        m[&fields[i % fields.len()]] = v.clone();
                    }
                    std::fs::write(dir.join(META_FILE), m.to_string()).unwrap();
                }
                Err(bytes) => std::fs::write(dir.join(META_FILE), bytes).unwrap(),
            }
            for (template, nums, content) in &d.parts {
                let p = runs.join(part_name(*template, *nums));
                match content {
                    Content::Bytes(b) => std::fs::write(&p, b).unwrap(),
                    Content::Ids(ids, right_hash) => {
                        write_ids(&p, ids, if *right_hash { &hash } else { "other" })
                    }
                    Content::TruncatedIds(ids, cut) => {
                        write_ids(&p, ids, &hash);
                        let len = std::fs::metadata(&p).unwrap().len();
                        let f = std::fs::OpenOptions::new().write(true).open(&p).unwrap();
                        f.set_len(*cut as u64 % len.max(1)).unwrap();
                    }
                }
            }
            let r = no_panic("status", &format!("{d:?}"), || status(&dir).map(|_| ()));
            std::fs::remove_dir_all(&dir).unwrap();
            r
        })
        .unwrap();
}
