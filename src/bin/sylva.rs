//! The `sylva` command line: list, render and benchmark the built-in scenes.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;
use sylva::output::{write_render, RunInfo};
use sylva::scenes::{self, SCENES};
use sylva::settings::Settings;
use sylva::stages::render_section1;
use sylva::Error;

const USAGE: &str = "usage:
  sylva scenes
  sylva render (SCENE | --all) [--out DIR] [--width W] [--height H] [--set KEY=VALUE]...
  sylva bench SCENE [--runs N] [--width W] [--height H] [--set KEY=VALUE]...";

/// A command-line mistake: message and exit code 2.
struct Usage(String);

impl From<Error> for Usage {
    fn from(e: Error) -> Self {
        Usage(e.to_string())
    }
}

struct RenderArgs {
    scenes: Vec<String>,
    out: PathBuf,
    settings: Settings,
    runs: u32,
}

fn parse_render(args: &[String], allow_all: bool) -> Result<RenderArgs, Usage> {
    let mut scenes_wanted = Vec::new();
    let mut out = PathBuf::from("out");
    let mut settings = Settings::default();
    let mut runs = 3;
    let mut i = 0;
    let value = |i: usize, flag: &str| -> Result<String, Usage> {
        args.get(i + 1)
            .cloned()
            .ok_or_else(|| Usage(format!("{flag} needs a value")))
    };
    while i < args.len() {
        let a = args[i].as_str();
        match a {
            "--all" if allow_all => scenes_wanted.extend(SCENES.iter().map(|s| s.to_string())),
            "--out" => {
                out = PathBuf::from(value(i, a)?);
                i += 1;
            }
            "--width" => {
                settings.apply("width", &value(i, a)?)?;
                i += 1;
            }
            "--height" => {
                settings.apply("height", &value(i, a)?)?;
                i += 1;
            }
            "--runs" if !allow_all => {
                let v = value(i, a)?;
                runs = v.parse().ok().filter(|n| *n > 0).ok_or_else(|| {
                    Usage(format!("--runs: '{v}' is not a positive whole number"))
                })?;
                i += 1;
            }
            "--set" => {
                let kv = value(i, a)?;
                let (k, v) = kv
                    .split_once('=')
                    .ok_or_else(|| Usage(format!("--set wants KEY=VALUE, got '{kv}'")))?;
                settings.apply(k, v)?;
                i += 1;
            }
            _ if a.starts_with('-') => return Err(Usage(format!("unknown option '{a}'"))),
            _ => {
                if !SCENES.contains(&a) {
                    return Err(Error::UnknownScene(a.to_string()).into());
                }
                scenes_wanted.push(a.to_string());
            }
        }
        i += 1;
    }
    if scenes_wanted.is_empty() {
        return Err(Usage(String::from("no scene named (see `sylva scenes`)")));
    }
    Ok(RenderArgs {
        scenes: scenes_wanted,
        out,
        settings,
        runs,
    })
}

fn render(args: &[String]) -> Result<(), Usage> {
    let ra = parse_render(args, true)?;
    for name in &ra.scenes {
        let scene = scenes::build(name, &ra.settings)?;
        eprintln!(
            "sylva: {name}: {} triangles, {}x{}",
            scene.mesh.triangles.len(),
            ra.settings.width,
            ra.settings.height
        );
        let mut last = Instant::now();
        let mut seconds = Vec::new();
        let stages = render_section1(&scene, &ra.settings, &mut |stage| {
            let now = Instant::now();
            let s = (now - last).as_secs_f64();
            seconds.push(s);
            eprintln!("sylva: {name}: {stage} ({s:.3} s)");
            last = now;
        })?;
        let entries = ra.settings.entries();
        let info = RunInfo {
            scene: name,
            settings: &entries,
            triangles: scene.mesh.triangles.len(),
            seconds: &seconds,
        };
        let dir = write_render(&ra.out, &info, &stages)?;
        eprintln!("sylva: {name}: wrote {}", dir.display());
    }
    Ok(())
}

fn bench(args: &[String]) -> Result<(), Usage> {
    let ra = parse_render(args, false)?;
    for name in &ra.scenes {
        let scene = scenes::build(name, &ra.settings)?;
        let mut totals: Vec<(&'static str, Vec<f64>)> = Vec::new();
        for _ in 0..ra.runs {
            let mut last = Instant::now();
            let mut k = 0;
            render_section1(&scene, &ra.settings, &mut |stage| {
                let now = Instant::now();
                if totals.len() <= k {
                    totals.push((stage, Vec::new()));
                }
                totals[k].1.push((now - last).as_secs_f64());
                k += 1;
                last = now;
            })?;
        }
        println!(
            "scene {name}: {} triangles, {}x{}, sz-size {}, {} runs (median seconds)",
            scene.mesh.triangles.len(),
            ra.settings.width,
            ra.settings.height,
            ra.settings.sz_size,
            ra.runs
        );
        let mut total = 0.0;
        for (stage, mut t) in totals {
            t.sort_by(|a, b| a.total_cmp(b));
            let median = t[t.len() / 2];
            total += median;
            println!("  {stage:<12} {median:.4}");
        }
        println!("  {:<12} {total:.4}", "total");
    }
    Ok(())
}

fn run(args: &[String]) -> Result<(), Usage> {
    match args.first().map(String::as_str) {
        Some("scenes") if args.len() == 1 => {
            for s in SCENES {
                println!("{s}");
            }
            Ok(())
        }
        Some("render") => render(&args[1..]),
        Some("bench") => bench(&args[1..]),
        Some("--help") | Some("-h") | Some("help") => {
            println!("{USAGE}");
            Ok(())
        }
        Some(other) => Err(Usage(format!("unknown command '{other}'\n{USAGE}"))),
        None => Err(Usage(USAGE.to_string())),
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(Usage(msg)) => {
            eprintln!("sylva: error: {msg}");
            ExitCode::from(2)
        }
    }
}
