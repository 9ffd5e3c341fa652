//! Render a built-in scene through the library, write it as a reference
//! render folder, write a second "candidate" render folder, and check the
//! candidate against the reference stage by stage, by the comparison the
//! reference's manifest recommends for each stage (`spec/oracle.md`).
//!
//! ```sh
//! cargo run --example render_and_check -- [SCENE] [OUT]   # defaults: needle-bundle, render-and-check
//! ```
//!
//! It writes `OUT/reference/SCENE/` and `OUT/candidate/SCENE/` (every stage,
//! lossless, and `manifest.json`), prints one line per stage (name, method,
//! failing pixels, pass or FAIL) and exits 0 when every stage passes, 1 when
//! one fails, 2 on bad input.
//!
//! Here the candidate is sylva itself, rendered a second time, so every
//! stage passes (the render is deterministic). To check a port, keep
//! [`write_reference`] and replace [`write_candidate`] by your renderer's
//! output: a folder holding the same stage files and a `manifest.json` that
//! names them (`spec/formats.md`, `spec/oracle.md`), then pass that folder to [`check`] as the
//! candidate. Only the reference's manifest chooses the comparisons.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use sylva::compare::{self, StageVerdict};
use sylva::error::Error;
use sylva::output::{write_render, RunInfo};
use sylva::settings::Settings;

/// The scene rendered when none is named.
const DEFAULT_SCENE: &str = "needle-bundle";
/// The output folder used when none is named.
const DEFAULT_OUT: &str = "render-and-check";
/// The picture size: small, so the example runs in moments.
const WIDTH: u32 = 80;
const HEIGHT: u32 = 60;

/// The scene's default settings at `WIDTH × HEIGHT`.
pub fn small_settings(scene: &str) -> Result<Settings, Error> {
    let mut s = sylva::scenes::default_settings(scene)?;
    s.apply("width", &WIDTH.to_string())?;
    s.apply("height", &HEIGHT.to_string())?;
    Ok(s)
}

/// Render `scene` with `settings` through the library's one entry and write
/// every stage and the manifest to `out/SCENE/`; return that folder.
pub fn render_into(scene: &str, settings: &Settings, out: &Path) -> Result<PathBuf, Error> {
    let r = sylva::render::render(scene, settings, &mut |_| {})?;
    let entries = settings.entries();
    // Timings are not measured here: every stage is recorded as 0 s.
    let seconds = vec![0.0; r.stages.len()];
    let info = RunInfo {
        scene: r.scene.polygons(),
        settings: &entries,
        seconds: &seconds,
        texel_boxes: r.scene.media_boxes(),
    };
    write_render(out, &info, &r.stages)
}

/// The reference render folder, `out/reference/SCENE/`.
pub fn write_reference(scene: &str, settings: &Settings, out: &Path) -> Result<PathBuf, Error> {
    render_into(scene, settings, &out.join("reference"))
}

/// The candidate render folder, `out/candidate/SCENE/`. A port replaces this
/// by its own renderer's output folder.
pub fn write_candidate(scene: &str, settings: &Settings, out: &Path) -> Result<PathBuf, Error> {
    render_into(scene, settings, &out.join("candidate"))
}

/// Every stage of `candidate` against `reference` by the reference
/// manifest's recommended comparisons.
pub fn check(reference: &Path, candidate: &Path) -> Result<Vec<StageVerdict>, Error> {
    compare::check(reference, candidate, &[])
}

/// One line per stage: name, method, failing pixels of all, pass or FAIL.
pub fn verdict_line(v: &StageVerdict) -> String {
    format!(
        "{:<14} {:<9} {:>6} of {:<6} failing (max {:<4}) {}",
        v.stage,
        v.method,
        v.report.failing,
        v.report.pixels,
        v.max_failing,
        if v.pass { "pass" } else { "FAIL" }
    )
}

/// Render, write both folders, check; the verdicts in stage order.
pub fn render_and_check(scene: &str, out: &Path) -> Result<Vec<StageVerdict>, Error> {
    let settings = small_settings(scene)?;
    let reference = write_reference(scene, &settings, out)?;
    let candidate = write_candidate(scene, &settings, out)?;
    check(&reference, &candidate)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let scene = args.first().map_or(DEFAULT_SCENE, String::as_str);
    let out = Path::new(args.get(1).map_or(DEFAULT_OUT, String::as_str));
    match render_and_check(scene, out) {
        Ok(verdicts) => {
            for v in &verdicts {
                println!("{}", verdict_line(v));
            }
            if verdicts.iter().all(|v| v.pass) {
                println!("{scene}: every stage passes");
                ExitCode::SUCCESS
            } else {
                println!("{scene}: some stage fails");
                ExitCode::from(1)
            }
        }
        Err(e) => {
            eprintln!("render_and_check: {e}");
            ExitCode::from(2)
        }
    }
}
