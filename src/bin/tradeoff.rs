//! `sylva tradeoff`: sweep one setting, measure time and error against a
//! converged reference, write a CSV, an SVG plot and images.

use super::progress::Reporter;
use super::{render_scene, Usage};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;
use sylva::settings::Settings;
use sylva::stages::{Stage, StageData};

/// One sweep: a scene, a setting, its values and the converged reference.
pub struct Sweep {
    /// Name of the sweep (its folder).
    pub id: &'static str,
    /// Scene.
    pub scene: &'static str,
    /// The setting swept.
    pub knob: &'static str,
    /// Values, coarse to fine.
    pub values: Vec<String>,
    /// Settings of the reference run (knob = finest, or a ground-truth mode).
    pub reference: Vec<(&'static str, &'static str)>,
    /// Settings every run of the sweep shares.
    pub base: Vec<(&'static str, &'static str)>,
    /// The reference is rendered again at each value (the knob moves the
    /// scene itself, as `distance` does), else once.
    pub paired: bool,
    /// Errors are measured inside the tree's screen box only (`far-tree`).
    pub roi: bool,
}

/// A sweep with one reference for all values, errors over the whole image.
fn sweep(
    id: &'static str,
    scene: &'static str,
    knob: &'static str,
    values: Vec<String>,
    reference: Vec<(&'static str, &'static str)>,
    base: Vec<(&'static str, &'static str)>,
) -> Sweep {
    Sweep {
        id,
        scene,
        knob,
        values,
        reference,
        base,
        paired: false,
        roi: false,
    }
}

fn v(xs: &[&str]) -> Vec<String> {
    xs.iter().map(|s| s.to_string()).collect()
}

/// The built-in sweeps (`spec/tradeoffs.md`).
pub fn sweeps() -> Vec<Sweep> {
    let small = vec![("width", "320"), ("height", "240")];
    let tiny = vec![("width", "160"), ("height", "120")];
    // The §2 ground truth: the needles as cylinders, 8 × 8 rays per pixel.
    let cylinders = vec![("conifer-mode", "cylinders"), ("supersample", "8")];
    // The §3 ground truth: the tree's full polygons, 8 × 8 samples, exact shadows.
    let far_truth = vec![
        ("far-fraction", FAR_NEVER),
        ("supersample", "8"),
        ("shadow-mode", "exact"),
    ];
    vec![
        sweep(
            "sz-size",
            "broadleaf",
            "sz-size",
            v(&["256", "512", "1024", "2048", "4096"]),
            vec![("shadow-mode", "exact")],
            small.clone(),
        ),
        sweep(
            "pcf-kernel",
            "broadleaf",
            "pcf-kernel",
            v(&["1", "3", "5", "7"]),
            vec![("shadow-mode", "exact")],
            small.clone(),
        ),
        sweep(
            "texel-step",
            "needle-bundle",
            "step",
            v(&["2", "1", "0.5", "0.25"]),
            vec![("step", "0.0625")],
            tiny.clone(),
        ),
        sweep(
            "shadow-step",
            "needle-bundle",
            "shadow-step",
            v(&["4", "2", "1", "0.5"]),
            vec![("shadow-step", "0.125")],
            tiny.clone(),
        ),
        // The light cache against the shadow-step sweep's converged
        // reference (0 is the literal E7 at the default shadow step).
        sweep(
            "light-cache",
            "needle-bundle",
            "light-cache",
            v(&["0", "4", "8", "16", "32"]),
            vec![("light-cache", "0"), ("shadow-step", "0.125")],
            tiny.clone(),
        ),
        // The light cache against the literal E7 it approximates, where it
        // saves the most (`pine`'s shadow rays).
        sweep(
            "pine-light-cache",
            "pine",
            "light-cache",
            v(&["2", "4", "8", "16"]),
            vec![("light-cache", "0")],
            tiny.clone(),
        ),
        sweep(
            "texel-resolution",
            "needle-bundle",
            "texel-resolution",
            v(&["4", "8", "16", "32"]),
            vec![("texel-resolution", "64")],
            tiny.clone(),
        ),
        sweep(
            "volume-step",
            "forest",
            "step",
            v(&["2", "1", "0.5", "0.25"]),
            vec![("step", "0.0625")],
            vec![("width", "160"), ("height", "120"), ("trees", "100")],
        ),
        sweep(
            "volume-resolution",
            "forest",
            "volume-resolution",
            v(&["8", "16", "32", "64"]),
            vec![("volume-resolution", "128")],
            vec![("width", "160"), ("height", "120"), ("trees", "100")],
        ),
        sweep(
            "level-bias",
            "forest",
            "level-bias",
            v(&["2", "1", "0", "-1"]),
            vec![("level-bias", "-4")],
            vec![("width", "160"), ("height", "120"), ("trees", "100")],
        ),
        sweep(
            "supersample",
            "broadleaf",
            "supersample",
            v(&["1", "2", "3", "4", "6"]),
            vec![("supersample", "16")],
            tiny.clone(),
        ),
        sweep(
            "needles-texel-resolution",
            "needle-bundle",
            "texel-resolution",
            v(&["8", "16", "32", "64"]),
            cylinders.clone(),
            tiny.clone(),
        ),
        sweep(
            "needles-gamma-matched",
            "needle-bundle",
            "gamma",
            v(&["10", "20", "40", "80", "160"]),
            vec![("conifer-mode", "cylinders")],
            vec![("width", "160"), ("height", "120"), ("supersample", "8")],
        ),
        sweep(
            "needles-supersample",
            "needle-bundle",
            "supersample",
            v(&["1", "2", "4"]),
            cylinders.clone(),
            tiny.clone(),
        ),
        sweep(
            "pine-texel-resolution",
            "pine",
            "texel-resolution",
            v(&["4", "8", "16", "32"]),
            cylinders.clone(),
            tiny.clone(),
        ),
        sweep(
            "pine-texels-supersample",
            "pine",
            "supersample",
            v(&["1", "2", "4"]),
            cylinders.clone(),
            tiny.clone(),
        ),
        sweep(
            "pine-cylinders-supersample",
            "pine",
            "supersample",
            v(&["1", "2", "4"]),
            cylinders.clone(),
            vec![
                ("width", "160"),
                ("height", "120"),
                ("conifer-mode", "cylinders"),
            ],
        ),
        sweep(
            "pine-gamma-matched",
            "pine",
            "gamma",
            v(&["20", "40", "80", "160", "320"]),
            vec![("conifer-mode", "cylinders")],
            vec![("width", "80"), ("height", "60"), ("supersample", "4")],
        ),
        Sweep {
            paired: true,
            roi: true,
            ..sweep(
                "far-tree-volumes",
                "far-tree",
                "distance",
                v(&["80", "160", "320", "640"]),
                far_truth.clone(),
                vec![("far-fraction", "1")],
            )
        },
        Sweep {
            paired: true,
            roi: true,
            ..sweep(
                "far-tree-polygons",
                "far-tree",
                "distance",
                v(&["80", "160", "320", "640"]),
                far_truth.clone(),
                vec![("far-fraction", FAR_NEVER)],
            )
        },
    ]
}

/// A `far-fraction` below every tree's screen fraction: every tree is near.
pub const FAR_NEVER: &str = "0.000001";

fn values_01(st: &Stage) -> Vec<f32> {
    match &st.data {
        StageData::U8 { data, .. } => data.iter().map(|v| *v as f32 / 255.0).collect(),
        StageData::F32 { data, .. } => data.clone(),
    }
}

fn stage<'a>(stages: &'a [Stage], name: &str) -> Option<&'a Stage> {
    stages.iter().find(|s| s.name == name)
}

/// Reference renders already made in this run, by scene and settings (a
/// reference shared by two sweeps is rendered once; its time is the first's).
pub type RefCache = std::collections::BTreeMap<String, (Vec<Stage>, f64)>;

/// One row of the CSV.
pub struct Row {
    value: String,
    seconds: f64,
    rmse: f64,
    max_error: f64,
    over: f64,
    shadow_diff: Option<f64>,
    reference_seconds: f64,
    bias: f64,
    region: Option<[u32; 4]>,
}

fn settings_for(
    scene: &str,
    pairs: &[(&str, &str)],
    extra: &[(String, String)],
) -> Result<Settings, Usage> {
    let mut s = sylva::scenes::default_settings(scene)?;
    for (k, val) in pairs {
        s.apply(k, val)?;
    }
    for (k, val) in extra {
        s.apply(k, val)?;
    }
    Ok(s)
}

/// Render `scene` with `s`, its progress shown as `label`: the stages and
/// the seconds they took.
fn run(
    scene: &str,
    s: &Settings,
    rep: &mut Reporter,
    label: &str,
) -> Result<(Vec<Stage>, f64), Usage> {
    rep.begin(label);
    let t0 = Instant::now();
    let (_, stages, _, _) = render_scene(scene, s, &mut |e| rep.event(e))?;
    let seconds = t0.elapsed().as_secs_f64();
    rep.end();
    Ok((stages, seconds))
}

fn png_of(path: &Path, st: &Stage) -> Result<(), Usage> {
    image::save_buffer_with_format(
        path,
        &st.view,
        st.width,
        st.height,
        image::ExtendedColorType::Rgb8,
        image::ImageFormat::Png,
    )
    .map_err(|e| Usage(format!("{}: {e}", path.display())))
}

/// The tree's screen box in `far-tree` (pixels `[x0, y0, x1, y1)`, top row
/// 0), one pixel wider on every side.
fn tree_rect(s: &Settings) -> Result<[u32; 4], Usage> {
    let (_, lo, hi, cam) = sylva::scenes::far_tree_setup(s)?;
    let m = cam.clip_from_world(s.width as f32 / s.height as f32);
    let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
    for c in 0..8 {
        let p = glam::Vec3::new(
            if c & 1 == 0 { lo.x } else { hi.x },
            if c & 2 == 0 { lo.y } else { hi.y },
            if c & 4 == 0 { lo.z } else { hi.z },
        );
        let q = m * p.extend(1.0);
        let (x, y) = (q.x / q.w, q.y / q.w);
        let (col, row) = (
            (x + 1.0) * 0.5 * s.width as f32,
            (1.0 - y) * 0.5 * s.height as f32,
        );
        x0 = x0.min(col);
        x1 = x1.max(col);
        y0 = y0.min(row);
        y1 = y1.max(row);
    }
    let clamp = |v: f32, hi: u32| (v.max(0.0) as u32).min(hi);
    Ok([
        clamp(x0 - 1.0, s.width),
        clamp(y0 - 1.0, s.height),
        clamp(x1 + 2.0, s.width),
        clamp(y1 + 2.0, s.height),
    ])
}

struct Errors {
    bias: f64,
    rmse: f64,
    max_error: f64,
    over: f64,
}

/// RMSE over every channel, largest error and fraction of pixels over 1/255
/// of `c` against `r`, inside `rect` (the whole image when `None`).
fn errors(r: &Stage, c: &Stage, rect: Option<[u32; 4]>) -> Errors {
    let (rv, cv) = (values_01(r), values_01(c));
    let ch = r.data.channels() as usize;
    let [x0, y0, x1, y1] = rect.unwrap_or([0, 0, r.width, r.height]);
    let (mut sq, mut max, mut over, mut n) = (0.0f64, 0.0f64, 0usize, 0usize);
    let mut signed = 0.0f64;
    for y in y0..y1 {
        for x in x0..x1 {
            let i = (y * r.width + x) as usize * ch;
            let mut worst = 0.0f64;
            for k in 0..ch {
                let diff = cv[i + k] as f64 - rv[i + k] as f64;
                signed += diff;
                let d = diff.abs();
                sq += d * d;
                worst = worst.max(d);
            }
            max = max.max(worst);
            over += (worst > 1.0 / 255.0) as usize;
            n += 1;
        }
    }
    Errors {
        bias: signed / (n * ch).max(1) as f64,
        rmse: sylva::math::sqrt64(sq / (n * ch).max(1) as f64),
        max_error: max,
        over: over as f64 / n.max(1) as f64,
    }
}

/// Per pixel of `c` against `r`, the largest absolute channel difference
/// (the `final` stage's units), with the image's width and height.
fn difference(r: &Stage, c: &Stage) -> (u32, u32, Vec<f32>) {
    let (rv, cv) = (values_01(r), values_01(c));
    let ch = r.data.channels() as usize;
    let d = rv
        .chunks(ch)
        .zip(cv.chunks(ch))
        .map(|(a, b)| {
            a.iter()
                .zip(b)
                .fold(0.0f32, |m, (x, y)| m.max((x - y).abs()))
        })
        .collect();
    (r.width, r.height, d)
}

/// The heat map colour of a difference `v` on the scale `[0, top]`: black
/// at 0, through red and yellow, white at `top`.
fn heat(v: f32, top: f32) -> [u8; 3] {
    let t = if top > 0.0 {
        (v / top).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let c = |x: f32| (x.clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
    [c(3.0 * t), c(3.0 * t - 1.0), c(3.0 * t - 2.0)]
}

/// `v` with four significant digits, in plain decimals from 0.001 to 10⁴.
fn significant(v: f64) -> String {
    if v == 0.0 || !(1e-3..1e4).contains(&v) {
        return format!("{v:.3e}");
    }
    let d = sylva::math::log10_64(v).floor() as i32;
    let decimals = (3 - d).max(0) as usize;
    format!("{v:.decimals$}")
}

/// The heat maps' colour bar, 0 to the sweep's largest difference `top`.
fn scale_svg(top: f32) -> String {
    let mut s = String::from("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"220\" height=\"34\" font-family=\"sans-serif\" font-size=\"11\">\n<defs><linearGradient id=\"g\">");
    for k in 0..=6 {
        let t = k as f32 / 6.0;
        let [r, g, b] = heat(t, 1.0);
        let _ = write!(
            s,
            "<stop offset=\"{t:.3}\" stop-color=\"rgb({r},{g},{b})\"/>"
        );
    }
    let _ = write!(
        s,
        "</linearGradient></defs>\n<rect x=\"10\" y=\"2\" width=\"200\" height=\"12\" fill=\"url(#g)\" stroke=\"black\"/>\n<text x=\"10\" y=\"28\">0</text><text x=\"210\" y=\"28\" text-anchor=\"end\">{}</text>\n</svg>\n",
        significant(top as f64)
    );
    s
}

/// JSON text of a string.
fn json_str(t: &str) -> String {
    let mut o = String::from("\"");
    for ch in t.chars() {
        match ch {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = write!(o, "\\u{:04x}", c as u32);
            }
            c => o.push(c),
        }
    }
    o.push('"');
    o
}

/// `sweep.json`: what the CSV's rows are measured against.
fn sidecar(sw: &Sweep, scale: f32) -> String {
    let pairs = |ps: &[(&str, &str)]| {
        ps.iter()
            .map(|(k, v)| format!("{}: {}", json_str(k), json_str(v)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "{{\n  \"id\": {},\n  \"scene\": {},\n  \"knob\": {},\n  \"base\": {{{}}},\n  \"reference\": {{{}}},\n  \"paired\": {},\n  \"errors_in\": {},\n  \"difference_scale\": {:e}\n}}\n",
        json_str(sw.id),
        json_str(sw.scene),
        json_str(sw.knob),
        pairs(&sw.base),
        pairs(&sw.reference),
        sw.paired,
        json_str(if sw.roi {
            "the tree's screen box (region)"
        } else {
            "the whole image"
        }),
        scale
    )
}

/// Run one sweep into `dir/<id>/`: `sweep.csv`, `sweep.json` (what it is
/// measured against), `plot.svg`, `final-<value>.png`, `diff-<value>.png`
/// (its difference from the reference as a heat map, one scale for the
/// sweep, drawn in `diff-scale.svg`), `reference.png` (and
/// `reference-<value>.png` for a paired sweep). Progress shows as `at` (the
/// sweep's place among those run, `[3/18]`), the scene, the value and its
/// place among the values.
// The sweep's inputs and where it reports; a struct would only rename them.
#[allow(clippy::too_many_arguments)]
pub fn run_sweep(
    sw: &Sweep,
    values: Option<Vec<String>>,
    extra: &[(String, String)],
    dir: &Path,
    cache: &mut RefCache,
    rep: &mut Reporter,
    at: &str,
) -> Result<Vec<Row>, Usage> {
    let out = dir.join(sw.id);
    std::fs::create_dir_all(&out).map_err(|e| Usage(format!("{}: {e}", out.display())))?;
    let mut base = sw.base.clone();
    if sw.knob == "pcf-kernel" {
        base.push(("shadow-mode", "pcf"));
    }
    let mut reference =
        |value: Option<&str>, rep: &mut Reporter| -> Result<(Vec<Stage>, f64), Usage> {
            let mut pairs = base.clone();
            if let Some(v) = value {
                pairs.push((sw.knob, v));
            }
            pairs.extend(sw.reference.iter().copied());
            let rs = settings_for(sw.scene, &pairs, extra)?;
            let key = format!("{} {:?}", sw.scene, rs.entries());
            if let Some(hit) = cache.get(&key) {
                return Ok(hit.clone());
            }
            let label = match value {
                Some(v) => format!("{at} {} reference at {}={v}", sw.scene, sw.knob),
                None => format!("{at} {} {} reference", sw.scene, sw.knob),
            };
            let made = run(sw.scene, &rs, rep, &label)?;
            cache.insert(key, made.clone());
            Ok(made)
        };
    let single = if sw.paired {
        None
    } else {
        let (stages, secs) = reference(None, rep)?;
        let f = stage(&stages, "final").ok_or_else(|| Usage(String::from("no final stage")))?;
        png_of(&out.join("reference.png"), f)?;
        Some((stages, secs))
    };
    let mut rows = Vec::new();
    let mut diffs = Vec::new();
    let values = values.unwrap_or_else(|| sw.values.clone());
    let n = values.len();
    for (k, value) in values.into_iter().enumerate() {
        let mut pairs = base.clone();
        pairs.push((sw.knob, value.as_str()));
        let s = settings_for(sw.scene, &pairs, extra)?;
        let label = format!("{at} {} {}={value} ({}/{n})", sw.scene, sw.knob, k + 1);
        let (stages, secs) = run(sw.scene, &s, rep, &label)?;
        let fin = stage(&stages, "final").ok_or_else(|| Usage(String::from("no final stage")))?;
        png_of(&out.join(format!("final-{value}.png")), fin)?;
        let paired_ref;
        let (ref_stages, ref_secs) = match &single {
            Some((st, secs)) => (st, *secs),
            None => {
                paired_ref = reference(Some(&value), rep)?;
                let f = stage(&paired_ref.0, "final")
                    .ok_or_else(|| Usage(String::from("no final stage")))?;
                png_of(&out.join(format!("reference-{value}.png")), f)?;
                if value == sw.values[sw.values.len() / 2] {
                    png_of(&out.join("reference.png"), f)?;
                }
                (&paired_ref.0, paired_ref.1)
            }
        };
        let ref_final =
            stage(ref_stages, "final").ok_or_else(|| Usage(String::from("no final stage")))?;
        let rect = if sw.roi { Some(tree_rect(&s)?) } else { None };
        let e = errors(ref_final, fin, rect);
        diffs.push((value.clone(), difference(ref_final, fin)));
        let shadow_diff = match (
            stage(ref_stages, "shadow-mask").map(values_01),
            stage(&stages, "shadow-mask").map(values_01),
        ) {
            (Some(r), Some(c)) if r.len() == c.len() => Some(
                r.iter()
                    .zip(&c)
                    .filter(|(a, b)| (**a > 0.5) != (**b > 0.5))
                    .count() as f64
                    / r.len().max(1) as f64,
            ),
            _ => None,
        };
        rows.push(Row {
            value,
            seconds: secs,
            rmse: e.rmse,
            max_error: e.max_error,
            over: e.over,
            shadow_diff,
            reference_seconds: ref_secs,
            bias: e.bias,
            region: rect,
        });
    }
    let mut csv = String::from(
        "value,seconds,rmse,max_error,fraction_over_1_255,shadow_class_differs,reference_seconds,bias,region\n",
    );
    for r in &rows {
        let _ = writeln!(
            csv,
            "{},{:.6},{:.6e},{:.6e},{:.6},{},{:.6},{:.6e},{}",
            r.value,
            r.seconds,
            r.rmse,
            r.max_error,
            r.over,
            r.shadow_diff
                .map_or(String::from(""), |d| format!("{d:.6}")),
            r.reference_seconds,
            r.bias,
            r.region.map_or(String::new(), |[x0, y0, x1, y1]| format!(
                "{x0} {y0} {x1} {y1}"
            ))
        );
    }
    // The heat maps share one scale: the sweep's largest difference.
    let scale = diffs
        .iter()
        .flat_map(|(_, (_, _, d))| d.iter())
        .fold(0.0f32, |m, v| m.max(*v));
    for (value, (dw, dh, d)) in &diffs {
        let rgb: Vec<u8> = d.iter().flat_map(|v| heat(*v, scale)).collect();
        let path = out.join(format!("diff-{value}.png"));
        image::save_buffer_with_format(
            &path,
            &rgb,
            *dw,
            *dh,
            image::ExtendedColorType::Rgb8,
            image::ImageFormat::Png,
        )
        .map_err(|e| Usage(format!("{}: {e}", path.display())))?;
    }
    std::fs::write(out.join("diff-scale.svg"), scale_svg(scale))
        .map_err(|e| Usage(format!("{e}")))?;
    std::fs::write(out.join("sweep.json"), sidecar(sw, scale))
        .map_err(|e| Usage(format!("{e}")))?;
    std::fs::write(out.join("sweep.csv"), csv).map_err(|e| Usage(format!("{e}")))?;
    std::fs::write(out.join("plot.svg"), svg(sw, &rows)).map_err(|e| Usage(format!("{e}")))?;
    Ok(rows)
}

/// One curve of a plot: its name and its points `(x, y, label)`.
struct Series {
    name: String,
    points: Vec<(f64, f64, String)>,
}

const COLOURS: [&str; 4] = ["steelblue", "darkorange", "seagreen", "firebrick"];

/// The tick value `k × 10^d` as people write it: `0.01`, `0.5`, `20`, `1e-5`.
fn tick_text(k: u32, d: i32) -> String {
    if !(-4..6).contains(&d) {
        return if k == 1 {
            format!("1e{d}")
        } else {
            format!("{k}e{d}")
        };
    }
    let v = k as f64 * 10f64.powi(d);
    let decimals = (-d).max(0) as usize;
    format!("{v:.decimals$}")
}

/// Ticks of a log axis over `[lo, hi]` (log10 values): `(log10 value, k,
/// e, level)` for the value `k × 10^e`, ascending within each level. Level 0
/// are the decades (`k = 1`), level 1 their multiples 2…9, level 2 the
/// tenths between (1.1…9.9 of a decade, `k` 11…99 with `e` one lower).
fn log_ticks(lo: f64, hi: f64) -> Vec<(f64, u32, i32, u8)> {
    let mut out = Vec::new();
    let (d0, d1) = (lo.floor() as i32, hi.ceil() as i32);
    for level in 0..3u8 {
        for d in d0..=d1 {
            let ks: Vec<u32> = match level {
                0 => vec![1],
                1 => (2..10).collect(),
                _ => (11..100).filter(|k| k % 10 != 0).collect(),
            };
            for k in ks {
                let e = if level == 2 { d - 1 } else { d };
                let l = e as f64 + sylva::math::log10_64(k as f64);
                if (lo..=hi).contains(&l) {
                    out.push((l, k, e, level));
                }
            }
        }
    }
    out
}

/// Which ticks get a label: every decade, then, while fewer than two are
/// labelled, the multiples 2…9, then, while fewer than three, the tenths;
/// a label nearer than `gap` (in `pos` units) to one already chosen is left
/// out.
fn labelled_ticks(ticks: &[(f64, u32, i32, u8)], pos: impl Fn(f64) -> f64, gap: f64) -> Vec<bool> {
    let mut chosen = vec![false; ticks.len()];
    let mut at: Vec<f64> = Vec::new();
    for level in 0..3u8 {
        if (level == 1 && at.len() >= 2) || (level == 2 && at.len() >= 3) {
            break;
        }
        for (i, t) in ticks.iter().enumerate() {
            let p = pos(t.0);
            if t.3 == level && at.iter().all(|q| (p - q).abs() >= gap) {
                chosen[i] = true;
                at.push(p);
            }
        }
    }
    chosen
}

/// Text escaped for SVG and HTML.
fn esc(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// An SVG plot of RMSE against `x_label`, both axes log10: decade ticks
/// labelled as numbers (minor ticks at 2…9), a light grid at the decades,
/// axis titles, each series a polyline with points labelled inside the plot
/// (a label that would overlap an earlier one is left out) and a legend.
fn plot(title: &str, x_label: &str, series: &[Series]) -> String {
    let (w, h) = (600.0, 400.0);
    // The plot area: left, right, top, bottom.
    let (al, ar, at, ab) = (70.0, w - 20.0, 34.0, h - 52.0);
    let l = |v: f64| sylva::math::log10_64(v.max(1e-9));
    let all = series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y, _) in all {
        x0 = x0.min(l(*x));
        x1 = x1.max(l(*x));
        y0 = y0.min(l(*y));
        y1 = y1.max(l(*y));
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let pad = |a: f64, b: f64| {
        let p = ((b - a) * 0.08).max(0.1);
        (a - p, b + p)
    };
    let (x0, x1) = pad(x0, x1);
    let (y0, y1) = pad(y0, y1);
    let lx = |lv: f64| al + (lv - x0) / (x1 - x0) * (ar - al);
    let ly = |lv: f64| ab - (lv - y0) / (y1 - y0) * (ab - at);
    let px = |x: f64| lx(l(x));
    let py = |y: f64| ly(l(y));
    let mut s = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"11\">\n");
    let _ = writeln!(s, "<rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>");
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"20\" text-anchor=\"middle\" font-size=\"13\">{}</text>",
        w / 2.0,
        esc(title)
    );
    // Grid at the decades, tick marks, labels.
    let ticks = log_ticks(x0, x1);
    for (t, labelled) in ticks.iter().zip(labelled_ticks(&ticks, lx, 40.0)) {
        let (x, len) = (lx(t.0), if t.3 == 0 { 6.0 } else { 3.0 });
        if t.3 == 0 {
            let _ = writeln!(
                s,
                "<line x1=\"{x:.1}\" y1=\"{at}\" x2=\"{x:.1}\" y2=\"{ab}\" stroke=\"#ddd\"/>"
            );
        }
        if t.3 < 2 || labelled {
            let _ = writeln!(
                s,
                "<line x1=\"{x:.1}\" y1=\"{ab}\" x2=\"{x:.1}\" y2=\"{}\" stroke=\"black\"/>",
                ab + len
            );
        }
        if labelled {
            let _ = writeln!(
                s,
                "<text x=\"{x:.1}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
                ab + 18.0,
                tick_text(t.1, t.2)
            );
        }
    }
    let ticks = log_ticks(y0, y1);
    for (t, labelled) in ticks.iter().zip(labelled_ticks(&ticks, ly, 16.0)) {
        let (y, len) = (ly(t.0), if t.3 == 0 { 6.0 } else { 3.0 });
        if t.3 == 0 {
            let _ = writeln!(
                s,
                "<line x1=\"{al}\" y1=\"{y:.1}\" x2=\"{ar}\" y2=\"{y:.1}\" stroke=\"#ddd\"/>"
            );
        }
        if t.3 < 2 || labelled {
            let _ = writeln!(
                s,
                "<line x1=\"{}\" y1=\"{y:.1}\" x2=\"{al}\" y2=\"{y:.1}\" stroke=\"black\"/>",
                al - len
            );
        }
        if labelled {
            let _ = writeln!(
                s,
                "<text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
                al - 8.0,
                y + 4.0,
                tick_text(t.1, t.2)
            );
        }
    }
    let _ = writeln!(
        s,
        "<rect x=\"{al}\" y=\"{at}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"black\"/>",
        ar - al,
        ab - at
    );
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"12\">{} (log scale)</text>",
        (al + ar) / 2.0,
        h - 12.0,
        esc(x_label)
    );
    let _ = writeln!(s, "<text x=\"16\" y=\"{0}\" transform=\"rotate(-90 16 {0})\" text-anchor=\"middle\" font-size=\"12\">RMSE against the reference (log scale)</text>", (at + ab) / 2.0);
    // Boxes of the labels placed so far: [x0, y0, x1, y1].
    let mut placed: Vec<[f64; 4]> = Vec::new();
    for (k, se) in series.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        let pts: Vec<String> = se
            .points
            .iter()
            .map(|(x, y, _)| format!("{:.1},{:.1}", px(*x), py(*y)))
            .collect();
        let _ = writeln!(
            s,
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{c}\"/>",
            pts.join(" ")
        );
        for (x, y, label) in &se.points {
            let (cx, cy) = (px(*x), py(*y));
            let _ = writeln!(
                s,
                "<circle cx=\"{cx:.1}\" cy=\"{cy:.1}\" r=\"4\" fill=\"{c}\"/>"
            );
            // About 6.2 px a character at 11 px; right of the point in the
            // plot's left half, left of it in the right half; above the
            // point unless that leaves the plot.
            let tw = 6.2 * label.chars().count() as f64;
            let right = cx < (al + ar) / 2.0;
            let mut bx = if right { cx + 7.0 } else { cx - 7.0 - tw };
            bx = bx.clamp(al + 2.0, (ar - 2.0 - tw).max(al + 2.0));
            let mut base = cy - 7.0;
            if base - 11.0 < at + 2.0 {
                base = cy + 16.0;
            }
            base = base.clamp(at + 13.0, ab - 3.0);
            let bb = [bx, base - 11.0, bx + tw, base + 2.0];
            let hits = |o: &[f64; 4]| bb[0] < o[2] && o[0] < bb[2] && bb[1] < o[3] && o[1] < bb[3];
            if placed.iter().any(hits) {
                continue;
            }
            placed.push(bb);
            let _ = writeln!(
                s,
                "<text x=\"{bx:.1}\" y=\"{base:.1}\" fill=\"{c}\">{}</text>",
                esc(label)
            );
        }
    }
    if series.len() > 1 {
        for (k, se) in series.iter().enumerate() {
            let c = COLOURS[k % COLOURS.len()];
            let y = at + 16.0 + 14.0 * k as f64;
            let _ = writeln!(s, "<rect x=\"{}\" y=\"{}\" width=\"10\" height=\"10\" fill=\"{c}\"/><text x=\"{}\" y=\"{}\">{}</text>", ar - 180.0, y - 9.0, ar - 165.0, y, esc(&se.name));
        }
    }
    s.push_str("</svg>\n");
    s
}

/// A sweep's curve: RMSE against seconds, or, for a paired sweep (whose
/// knob moves the scene), against the knob's value.
fn series(sw: &Sweep, rows: &[Row]) -> Series {
    Series {
        name: String::from(sw.id),
        points: rows
            .iter()
            .map(|r| {
                let x = if sw.paired {
                    r.value.parse::<f64>().unwrap_or(r.seconds)
                } else {
                    r.seconds
                };
                (x, r.rmse, format!("{}={}", sw.knob, r.value))
            })
            .collect(),
    }
}

fn x_label(sw: &Sweep) -> &'static str {
    if sw.paired {
        sw.knob
    } else {
        "seconds"
    }
}

/// The SVG plot of one sweep.
fn svg(sw: &Sweep, rows: &[Row]) -> String {
    let what = if sw.paired {
        "error vs knob"
    } else {
        "error vs time"
    };
    plot(
        &format!("{}: {} on {} ({what}, log-log)", sw.id, sw.knob, sw.scene),
        x_label(sw),
        &[series(sw, rows)],
    )
}

/// Sweeps of one scene and knob against one reference (texels against
/// cylinders, volumes against polygons) in one plot: `DIR/compare-<knob>-<scene>.svg`.
pub fn comparisons(done: &[(&Sweep, Vec<Row>)], dir: &Path) -> Result<Vec<String>, Usage> {
    let mut files = Vec::new();
    for (i, (sw, _)) in done.iter().enumerate() {
        let same: Vec<&(&Sweep, Vec<Row>)> = done
            .iter()
            .filter(|(o, _)| {
                o.scene == sw.scene && o.knob == sw.knob && o.reference == sw.reference
            })
            .collect();
        // Once per group, at its first member.
        let first = done.iter().position(|(o, _)| {
            o.scene == sw.scene && o.knob == sw.knob && o.reference == sw.reference
        });
        if same.len() < 2 || first != Some(i) {
            continue;
        }
        let name = format!("compare-{}-{}.svg", sw.knob, sw.scene);
        let series: Vec<Series> = same.iter().map(|(o, rows)| series(o, rows)).collect();
        let title = format!(
            "{} on {}: {}",
            sw.knob,
            sw.scene,
            same.iter()
                .map(|(o, _)| o.id)
                .collect::<Vec<_>>()
                .join(" vs ")
        );
        std::fs::write(dir.join(&name), plot(&title, x_label(sw), &series))
            .map_err(|e| Usage(format!("{e}")))?;
        files.push(name);
    }
    Ok(files)
}

/// `index.html`: every sweep's plot and its coarsest, middle and finest images.
pub fn index_html(done: &[(&Sweep, Vec<String>)], compared: &[String]) -> String {
    let mut s = String::from("<!doctype html><html><head><meta charset=\"utf-8\"><title>sylva trade-offs</title></head><body><h1>sylva: speed against accuracy</h1>\n");
    if !compared.is_empty() {
        s.push_str("<h2>Techniques against one ground truth</h2>\n");
        for f in compared {
            let _ = writeln!(s, "<img src=\"{f}\">");
        }
    }
    let fig = "<figure style=\"display:inline-block;vertical-align:top;margin:4px 12px\">";
    for (sw, values) in done {
        let _ = writeln!(s, "<h2>{} ({} on {})</h2><p><a href=\"{0}/sweep.csv\">sweep.csv</a> · <a href=\"{0}/sweep.json\">sweep.json</a> (the reference)</p><img src=\"{0}/plot.svg\"><br>", sw.id, sw.knob, sw.scene);
        if !sw.paired {
            let _ = writeln!(s, "<div>{fig}<img src=\"{}/reference.png\"><figcaption>reference</figcaption></figure></div>", sw.id);
        }
        let mut picks: Vec<&String> = [values.first(), values.get(values.len() / 2), values.last()]
            .into_iter()
            .flatten()
            .collect();
        picks.dedup();
        for v in picks {
            let _ = write!(
                s,
                "<div>{fig}<img src=\"{}/final-{v}.png\"><figcaption>{}={v}</figcaption></figure>",
                sw.id, sw.knob
            );
            if sw.paired {
                let _ = write!(s, "{fig}<img src=\"{}/reference-{v}.png\"><figcaption>reference at {}={v}</figcaption></figure>", sw.id, sw.knob);
            }
            let _ = writeln!(s, "{fig}<img src=\"{0}/diff-{v}.png\"><figcaption>|difference from the reference|,<br>max over channels<br><img src=\"{0}/diff-scale.svg\"></figcaption></figure></div>", sw.id);
        }
    }
    s.push_str("</body></html>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::{heat, labelled_ticks, log_ticks, significant, tick_text};

    #[test]
    fn tick_values_read_as_numbers() {
        assert_eq!(tick_text(1, -2), "0.01");
        assert_eq!(tick_text(5, -1), "0.5");
        assert_eq!(tick_text(1, 0), "1");
        assert_eq!(tick_text(2, 1), "20");
        assert_eq!(tick_text(1, -5), "1e-5");
        assert_eq!(tick_text(3, 7), "3e7");
    }

    #[test]
    fn log_ticks_are_decades_their_multiples_and_tenths() {
        // log10 from -2 to 0.4: decades 0.01, 0.1, 1; multiples 2…9 × 0.01,
        // 2…9 × 0.1 and 2 (log10 2 = 0.301 < 0.4 < log10 3 = 0.477).
        let t = log_ticks(-2.0, 0.4);
        let level = |n: u8| t.iter().filter(|x| x.3 == n).count();
        let decades: Vec<i32> = t.iter().filter(|x| x.3 == 0).map(|x| x.2).collect();
        assert_eq!(decades, [-2, -1, 0]);
        assert_eq!(level(1), 8 + 8 + 1);
        // Tenths: 81 between 0.01 and 0.1, 81 between 0.1 and 1, 1.1…2.5
        // (log10 2.5 = 0.398 < 0.4 < log10 2.6 = 0.415) less 2.0: 14.
        assert_eq!(level(2), 81 + 81 + 14);
        // Three decades labelled: nothing else.
        let on = labelled_ticks(&t, |l| 100.0 * l, 10.0);
        assert!(t.iter().zip(&on).all(|(x, o)| *o == (x.3 == 0)));
    }

    #[test]
    fn a_narrow_axis_labels_multiples_then_tenths() {
        // 0.08500 to 0.17002 (log10 -1.0706 to -0.7695): one decade (0.1)
        // and one multiple (0.09) inside, so tenths are labelled too, in
        // ascending order, each at least 20 units (1000 a decade) from those
        // chosen: 0.085 (24.8 from 0.09), 0.095 (23.5 from 0.09, 22.3 from
        // 0.1), 0.11 … 0.17 (41.4 down to 26.3 apart); 0.086 … 0.089 and the
        // other hundredths near 0.09 and 0.1 are left out.
        let (lo, hi) = (-1.0706, -0.7695);
        let t = log_ticks(lo, hi);
        let on = labelled_ticks(&t, |l| 1000.0 * l, 20.0);
        let mut names: Vec<String> = t
            .iter()
            .zip(&on)
            .filter(|(_, o)| **o)
            .map(|(x, _)| tick_text(x.1, x.2))
            .collect();
        names.sort();
        assert_eq!(
            names,
            [
                "0.085", "0.09", "0.095", "0.1", "0.11", "0.12", "0.13", "0.14", "0.15", "0.16",
                "0.17"
            ]
        );
    }

    #[test]
    fn heat_runs_black_red_yellow_white() {
        assert_eq!(heat(0.0, 2.0), [0, 0, 0]);
        assert_eq!(heat(1.0, 3.0), [255, 0, 0]);
        assert_eq!(heat(2.0, 3.0), [255, 255, 0]);
        assert_eq!(heat(2.0, 2.0), [255, 255, 255]);
        assert_eq!(heat(1.0, 0.0), [0, 0, 0]);
    }

    #[test]
    fn scale_values_have_four_significant_digits() {
        assert_eq!(significant(0.22275442), "0.2228");
        assert_eq!(significant(0.0012341), "0.001234");
        assert_eq!(significant(12.5), "12.50");
        assert_eq!(significant(2e-5), "2.000e-5");
    }
}
