//! `sylva tradeoff`: sweep one setting, measure time and error against a
//! converged reference, write a CSV, an SVG plot and images.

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

fn run(scene: &str, s: &Settings) -> Result<(Vec<Stage>, f64), Usage> {
    let t0 = Instant::now();
    let (_, stages, _, _) = render_scene(scene, s, &mut |_| {})?;
    Ok((stages, t0.elapsed().as_secs_f64()))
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

/// Run one sweep into `dir/<id>/`: `sweep.csv`, `plot.svg`, `final-<value>.png`,
/// `reference.png` (and `reference-<value>.png` for a paired sweep).
pub fn run_sweep(
    sw: &Sweep,
    values: Option<Vec<String>>,
    extra: &[(String, String)],
    dir: &Path,
    cache: &mut RefCache,
) -> Result<Vec<Row>, Usage> {
    let out = dir.join(sw.id);
    std::fs::create_dir_all(&out).map_err(|e| Usage(format!("{}: {e}", out.display())))?;
    let mut base = sw.base.clone();
    if sw.knob == "pcf-kernel" {
        base.push(("shadow-mode", "pcf"));
    }
    let mut reference = |value: Option<&str>| -> Result<(Vec<Stage>, f64), Usage> {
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
        let made = run(sw.scene, &rs)?;
        cache.insert(key, made.clone());
        Ok(made)
    };
    let single = if sw.paired {
        None
    } else {
        let (stages, secs) = reference(None)?;
        let f = stage(&stages, "final").ok_or_else(|| Usage(String::from("no final stage")))?;
        png_of(&out.join("reference.png"), f)?;
        Some((stages, secs))
    };
    let mut rows = Vec::new();
    for value in values.unwrap_or_else(|| sw.values.clone()) {
        let mut pairs = base.clone();
        pairs.push((sw.knob, value.as_str()));
        let s = settings_for(sw.scene, &pairs, extra)?;
        let (stages, secs) = run(sw.scene, &s)?;
        let fin = stage(&stages, "final").ok_or_else(|| Usage(String::from("no final stage")))?;
        png_of(&out.join(format!("final-{value}.png")), fin)?;
        let paired_ref;
        let (ref_stages, ref_secs) = match &single {
            Some((st, secs)) => (st, *secs),
            None => {
                paired_ref = reference(Some(&value))?;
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
    let _ = writeln!(
        csv,
        "# reference: {}{}{}",
        sw.reference
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(" "),
        if sw.paired {
            format!(" at each {}", sw.knob)
        } else {
            String::new()
        },
        if sw.roi {
            "; errors inside the tree's screen box"
        } else {
            ""
        }
    );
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

/// An SVG plot of RMSE (log) against `x_label` (log): labelled axes with
/// their ranges, each series a polyline with labelled points and a legend.
fn plot(title: &str, x_label: &str, series: &[Series]) -> String {
    let (w, h, m) = (520.0, 340.0, 60.0);
    let l = |v: f64| sylva::math::log10_64(v.max(1e-6));
    let all = series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (x, y, _) in all {
        x0 = x0.min(l(*x));
        x1 = x1.max(l(*x));
        y0 = y0.min(l(*y));
        y1 = y1.max(l(*y));
    }
    let (x0, x1) = (x0 - 0.1, x1 + 0.1);
    let (y0, y1) = (y0 - 0.1, y1 + 0.1);
    let px = |x: f64| m + (l(x) - x0) / (x1 - x0) * (w - 1.5 * m);
    let py = |y: f64| h - m - (l(y) - y0) / (y1 - y0) * (h - 1.5 * m);
    let mut s = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"11\">\n");
    let _ = writeln!(s, "<rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>");
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"18\" text-anchor=\"middle\" font-size=\"13\">{title}</text>",
        w / 2.0
    );
    let _ = writeln!(
        s,
        "<line x1=\"{m}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/>",
        h - m,
        w - m / 2.0,
        h - m
    );
    let _ = writeln!(
        s,
        "<line x1=\"{m}\" y1=\"{}\" x2=\"{m}\" y2=\"{}\" stroke=\"black\"/>",
        h - m,
        m / 2.0
    );
    let _ = writeln!(s, "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{x_label} (log10 from {:.2} to {:.2})</text>", w / 2.0, h - m / 2.5, x0, x1);
    let _ = writeln!(s, "<text x=\"14\" y=\"{}\" transform=\"rotate(-90 14 {})\" text-anchor=\"middle\">RMSE vs reference (log10 from {:.2} to {:.2})</text>", h / 2.0, h / 2.0, y0, y1);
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
            let _ = writeln!(s, "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"4\" fill=\"{c}\"/><text x=\"{:.1}\" y=\"{:.1}\">{label}</text>", px(*x), py(*y), px(*x) + 6.0, py(*y) - 6.0);
        }
        if series.len() > 1 {
            let ly = 36.0 + 14.0 * k as f64;
            let _ = writeln!(s, "<rect x=\"{}\" y=\"{}\" width=\"10\" height=\"10\" fill=\"{c}\"/><text x=\"{}\" y=\"{}\">{}</text>", w - 190.0, ly - 9.0, w - 175.0, ly, se.name);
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
    for (sw, values) in done {
        let _ = writeln!(s, "<h2>{} ({} on {})</h2><p><a href=\"{0}/sweep.csv\">sweep.csv</a></p><img src=\"{0}/plot.svg\"><br>", sw.id, sw.knob, sw.scene);
        let picks = [values.first(), values.get(values.len() / 2), values.last()];
        for v in picks.iter().flatten() {
            let _ = writeln!(s, "<figure style=\"display:inline-block\"><img src=\"{}/final-{v}.png\"><figcaption>{}={v}</figcaption></figure>", sw.id, sw.knob);
            if sw.paired {
                let _ = writeln!(s, "<figure style=\"display:inline-block\"><img src=\"{}/reference-{v}.png\"><figcaption>reference at {}={v}</figcaption></figure>", sw.id, sw.knob);
            }
        }
        if !sw.paired {
            let _ = writeln!(s, "<figure style=\"display:inline-block\"><img src=\"{}/reference.png\"><figcaption>reference</figcaption></figure>", sw.id);
        }
    }
    s.push_str("</body></html>\n");
    s
}
