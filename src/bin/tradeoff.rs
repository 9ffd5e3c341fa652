//! `sylva tradeoff`: sweep one setting, measure time and error against a
//! converged reference, write a CSV, an SVG plot and images (P7).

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
}

fn v(xs: &[&str]) -> Vec<String> {
    xs.iter().map(|s| s.to_string()).collect()
}

/// The built-in sweeps (`spec/tradeoffs.md`).
pub fn sweeps() -> Vec<Sweep> {
    let small = vec![("width", "320"), ("height", "240")];
    let tiny = vec![("width", "160"), ("height", "120")];
    vec![
        Sweep {
            id: "sz-size",
            scene: "broadleaf",
            knob: "sz-size",
            values: v(&["256", "512", "1024", "2048", "4096"]),
            reference: vec![("shadow-mode", "exact")],
            base: small.clone(),
        },
        Sweep {
            id: "pcf-kernel",
            scene: "broadleaf",
            knob: "pcf-kernel",
            values: v(&["1", "3", "5", "7"]),
            reference: vec![("shadow-mode", "exact")],
            base: small.clone(),
        },
        Sweep {
            id: "texel-step",
            scene: "needle-bundle",
            knob: "step",
            values: v(&["2", "1", "0.5", "0.25"]),
            reference: vec![("step", "0.0625")],
            base: tiny.clone(),
        },
        Sweep {
            id: "shadow-step",
            scene: "needle-bundle",
            knob: "shadow-step",
            values: v(&["4", "2", "1", "0.5"]),
            reference: vec![("shadow-step", "0.125")],
            base: tiny.clone(),
        },
        Sweep {
            id: "texel-resolution",
            scene: "needle-bundle",
            knob: "texel-resolution",
            values: v(&["4", "8", "16", "32"]),
            reference: vec![("texel-resolution", "64")],
            base: tiny.clone(),
        },
        Sweep {
            id: "volume-step",
            scene: "forest",
            knob: "step",
            values: v(&["2", "1", "0.5", "0.25"]),
            reference: vec![("step", "0.0625")],
            base: vec![("width", "160"), ("height", "120"), ("trees", "100")],
        },
        Sweep {
            id: "volume-resolution",
            scene: "forest",
            knob: "volume-resolution",
            values: v(&["8", "16", "32", "64"]),
            reference: vec![("volume-resolution", "128")],
            base: vec![("width", "160"), ("height", "120"), ("trees", "100")],
        },
        Sweep {
            id: "level-bias",
            scene: "forest",
            knob: "level-bias",
            values: v(&["2", "1", "0", "-1"]),
            reference: vec![("level-bias", "-4")],
            base: vec![("width", "160"), ("height", "120"), ("trees", "100")],
        },
    ]
}

fn values_01(st: &Stage) -> Vec<f32> {
    match &st.data {
        StageData::U8 { data, .. } => data.iter().map(|v| *v as f32 / 255.0).collect(),
        StageData::F32 { data, .. } => data.clone(),
    }
}

fn stage<'a>(stages: &'a [Stage], name: &str) -> Option<&'a Stage> {
    stages.iter().find(|s| s.name == name)
}

/// One row of the CSV.
pub struct Row {
    value: String,
    seconds: f64,
    rmse: f64,
    max_error: f64,
    over: f64,
    shadow_diff: Option<f64>,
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

/// Run one sweep into `dir/<id>/`: `sweep.csv`, `plot.svg`, `final-<value>.png`, `reference.png`.
pub fn run_sweep(
    sw: &Sweep,
    values: Option<Vec<String>>,
    extra: &[(String, String)],
    dir: &Path,
) -> Result<Vec<Row>, Usage> {
    let out = dir.join(sw.id);
    std::fs::create_dir_all(&out).map_err(|e| Usage(format!("{}: {e}", out.display())))?;
    let mut base = sw.base.clone();
    if sw.knob == "pcf-kernel" {
        base.push(("shadow-mode", "pcf"));
    }
    let mut ref_pairs = base.clone();
    ref_pairs.extend(sw.reference.iter().copied());
    let rs = settings_for(sw.scene, &ref_pairs, extra)?;
    let (ref_stages, ref_secs) = run(sw.scene, &rs)?;
    let ref_final =
        stage(&ref_stages, "final").ok_or_else(|| Usage(String::from("no final stage")))?;
    png_of(&out.join("reference.png"), ref_final)?;
    let rv = values_01(ref_final);
    let ref_mask = stage(&ref_stages, "shadow-mask").map(values_01);
    let mut rows = Vec::new();
    for value in values.unwrap_or_else(|| sw.values.clone()) {
        let mut pairs = base.clone();
        pairs.push((sw.knob, value.as_str()));
        let s = settings_for(sw.scene, &pairs, extra)?;
        let (stages, secs) = run(sw.scene, &s)?;
        let fin = stage(&stages, "final").ok_or_else(|| Usage(String::from("no final stage")))?;
        png_of(&out.join(format!("final-{value}.png")), fin)?;
        let cv = values_01(fin);
        let (mut sq, mut max) = (0.0f64, 0.0f64);
        let ch = fin.data.channels() as usize;
        let mut over = 0usize;
        for (px_r, px_c) in rv.chunks(ch).zip(cv.chunks(ch)) {
            let mut worst = 0.0f64;
            for (a, b) in px_r.iter().zip(px_c) {
                let d = (*a as f64 - *b as f64).abs();
                sq += d * d;
                worst = worst.max(d);
            }
            max = max.max(worst);
            if worst > 1.0 / 255.0 {
                over += 1;
            }
        }
        let pixels = (rv.len() / ch).max(1);
        let shadow_diff = match (&ref_mask, stage(&stages, "shadow-mask").map(values_01)) {
            (Some(r), Some(c)) => Some(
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
            rmse: (sq / rv.len().max(1) as f64).sqrt(),
            max_error: max,
            over: over as f64 / pixels as f64,
            shadow_diff,
        });
    }
    let mut csv =
        String::from("value,seconds,rmse,max_error,fraction_over_1_255,shadow_class_differs\n");
    for r in &rows {
        let _ = writeln!(
            csv,
            "{},{:.6},{:.6e},{:.6e},{:.6},{}",
            r.value,
            r.seconds,
            r.rmse,
            r.max_error,
            r.over,
            r.shadow_diff
                .map_or(String::from(""), |d| format!("{d:.6}"))
        );
    }
    let _ = writeln!(
        csv,
        "# reference: {} ({:.3} s)",
        sw.reference
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(" "),
        ref_secs
    );
    std::fs::write(out.join("sweep.csv"), csv).map_err(|e| Usage(format!("{e}")))?;
    std::fs::write(out.join("plot.svg"), svg(sw, &rows)).map_err(|e| Usage(format!("{e}")))?;
    Ok(rows)
}

/// An SVG plot of RMSE against seconds, both on log scales, points labelled.
fn svg(sw: &Sweep, rows: &[Row]) -> String {
    let (w, h, m) = (480.0, 320.0, 60.0);
    let lx = |x: f64| x.max(1e-6).log10();
    let ly = |y: f64| y.max(1e-6).log10();
    let (x0, x1) = rows.iter().fold((f64::MAX, f64::MIN), |(a, b), r| {
        (a.min(lx(r.seconds)), b.max(lx(r.seconds)))
    });
    let (y0, y1) = rows.iter().fold((f64::MAX, f64::MIN), |(a, b), r| {
        (a.min(ly(r.rmse)), b.max(ly(r.rmse)))
    });
    let (x0, x1) = (x0 - 0.1, x1 + 0.1);
    let (y0, y1) = (y0 - 0.1, y1 + 0.1);
    let px = |x: f64| m + (lx(x) - x0) / (x1 - x0) * (w - 1.5 * m);
    let py = |y: f64| h - m - (ly(y) - y0) / (y1 - y0) * (h - 1.5 * m);
    let mut s = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"11\">\n");
    let _ = writeln!(s, "<rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>");
    let _ = writeln!(s, "<text x=\"{}\" y=\"18\" text-anchor=\"middle\" font-size=\"13\">{}: {} on {} (error vs time, log-log)</text>", w / 2.0, sw.id, sw.knob, sw.scene);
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
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">seconds (log10 from {:.2} to {:.2})</text>",
        w / 2.0,
        h - m / 2.5,
        x0,
        x1
    );
    let _ = writeln!(s, "<text x=\"14\" y=\"{}\" transform=\"rotate(-90 14 {})\" text-anchor=\"middle\">RMSE vs reference (log10 from {:.2} to {:.2})</text>", h / 2.0, h / 2.0, y0, y1);
    let pts: Vec<String> = rows
        .iter()
        .map(|r| format!("{:.1},{:.1}", px(r.seconds), py(r.rmse)))
        .collect();
    let _ = writeln!(
        s,
        "<polyline points=\"{}\" fill=\"none\" stroke=\"steelblue\"/>",
        pts.join(" ")
    );
    for r in rows {
        let _ = writeln!(s, "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"4\" fill=\"steelblue\"/><text x=\"{:.1}\" y=\"{:.1}\">{}={}</text>", px(r.seconds), py(r.rmse), px(r.seconds) + 6.0, py(r.rmse) - 6.0, sw.knob, r.value);
    }
    s.push_str("</svg>\n");
    s
}

/// `index.html`: every sweep's plot and its coarsest, middle and finest images.
pub fn index_html(done: &[(&Sweep, Vec<String>)]) -> String {
    let mut s = String::from("<!doctype html><html><head><meta charset=\"utf-8\"><title>sylva trade-offs</title></head><body><h1>sylva: speed against accuracy</h1>\n");
    for (sw, values) in done {
        let _ = writeln!(s, "<h2>{} ({} on {})</h2><p><a href=\"{0}/sweep.csv\">sweep.csv</a></p><img src=\"{0}/plot.svg\"><br>", sw.id, sw.knob, sw.scene);
        let picks = [values.first(), values.get(values.len() / 2), values.last()];
        for v in picks.iter().flatten() {
            let _ = writeln!(s, "<figure style=\"display:inline-block\"><img src=\"{}/final-{v}.png\"><figcaption>{}={v}</figcaption></figure>", sw.id, sw.knob);
        }
        let _ = writeln!(s, "<figure style=\"display:inline-block\"><img src=\"{}/reference.png\"><figcaption>reference</figcaption></figure>", sw.id);
    }
    s.push_str("</body></html>\n");
    s
}
