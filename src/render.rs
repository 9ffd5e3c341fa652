//! The library's one render entry: a built-in scene and its settings in,
//! every stage of its technique and what the manifest needs out,
//! supersampling included. The command line, the tests, the snapshot tests
//! and the examples all render through [`render`]; the dispatch from a
//! scene to its technique exists only here (and in the scene table,
//! [`crate::scenes::SCENE_TABLE`], that names each scene's builder).
//!
//! ```
//! use sylva::{render, settings::Settings};
//! let mut s = sylva::scenes::default_settings("broadleaf").unwrap();
//! s.apply("width", "32").unwrap();
//! s.apply("height", "24").unwrap();
//! s.apply("sz-size", "64").unwrap();
//! let r = render::render("broadleaf", &s, &mut |_| {}).unwrap();
//! assert_eq!(r.stages.len(), 8);
//! assert_eq!(r.stages.last().unwrap().name, "final");
//! ```

use crate::error::Error;
use crate::landscape::{Landscape, Technique};
use crate::scene::Scene;
use crate::scenes;
use crate::section2::TexelScene;
use crate::section3::VolumeScene;
use crate::settings::Settings;
pub use crate::stages::Frame;
use crate::stages::{
    render_landscape, render_section1_in, render_section2, render_section3, resolve_supersample,
    Stage,
};
use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;

/// A scene built for its technique.
// One value per render, built once: the size of the largest variant costs
// nothing worth a box.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum BuiltScene {
    /// §1: polygons.
    Polygons(Scene),
    /// §1: polygons whose SZ-buffer is fitted to the world box `(lo, hi)`
    /// (`section1::light_clip_from_bounds`) instead of to every vertex (an
    /// authored scene's `sz_extent`).
    FittedPolygons(Scene, (glam::Vec3, glam::Vec3)),
    /// §2: texel boxes and polygons.
    Texels(TexelScene),
    /// §3: texcells over a terrain.
    Volumes(VolumeScene),
    /// §4: all three, each tree classified.
    Landscape(Landscape),
}

impl BuiltScene {
    /// Build the built-in scene `name` with `settings` by its builder in the
    /// scene table.
    pub fn build(name: &str, settings: &Settings) -> Result<BuiltScene, Error> {
        Ok(match scenes::technique(name)? {
            Technique::Polygons => BuiltScene::Polygons(scenes::build(name, settings)?),
            Technique::Texels => BuiltScene::Texels(scenes::build_texels(name, settings)?),
            Technique::Volumes => BuiltScene::Volumes(scenes::build_volumes(name, settings)?),
            Technique::Landscape => BuiltScene::Landscape(scenes::build_landscape(name, settings)?),
        })
    }

    /// Its technique.
    pub fn technique(&self) -> Technique {
        match self {
            BuiltScene::Polygons(_) | BuiltScene::FittedPolygons(..) => Technique::Polygons,
            BuiltScene::Texels(_) => Technique::Texels,
            BuiltScene::Volumes(_) => Technique::Volumes,
            BuiltScene::Landscape(_) => Technique::Landscape,
        }
    }

    /// The polygons (camera, sun, sky, trees) every technique has.
    pub fn polygons(&self) -> &Scene {
        match self {
            BuiltScene::Polygons(s) | BuiltScene::FittedPolygons(s, _) => s,
            BuiltScene::Texels(t) => &t.polygons,
            BuiltScene::Volumes(v) => &v.polygons,
            BuiltScene::Landscape(l) => &l.polygons,
        }
    }

    /// The §2 part, if any.
    pub fn texels(&self) -> Option<&TexelScene> {
        match self {
            BuiltScene::Texels(t) => Some(t),
            BuiltScene::Landscape(l) => Some(&l.texels),
            _ => None,
        }
    }

    /// The §3 part, if any.
    pub fn volumes(&self) -> Option<&VolumeScene> {
        match self {
            BuiltScene::Volumes(v) => Some(v),
            BuiltScene::Landscape(l) => Some(&l.volumes),
            _ => None,
        }
    }

    /// Texel boxes (§2's, the landscape's conifers and grass).
    pub fn texel_boxes(&self) -> usize {
        self.texels().map_or(0, |t| t.boxes.len())
    }

    /// Texel boxes and texcells (the manifest's `texel_boxes`).
    pub fn media_boxes(&self) -> usize {
        self.texel_boxes() + self.volumes().map_or(0, |v| v.cells.len())
    }

    /// Render every stage of its technique at `settings`' size (no
    /// supersampling: see [`render`]), reporting [`Progress::Work`] and
    /// [`Progress::StageDone`] to `progress` as it goes.
    pub fn stages(
        &self,
        settings: &Settings,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<Vec<Stage>, Error> {
        self.stages_in(settings, &mut Frame::new(), progress)
    }

    /// [`BuiltScene::stages`] on the buffers `frame` kept from earlier
    /// frames (§1 uses them; the same stages, to the bit).
    pub fn stages_in(
        &self,
        settings: &Settings,
        frame: &mut Frame,
        progress: &mut dyn FnMut(Progress),
    ) -> Result<Vec<Stage>, Error> {
        match self {
            BuiltScene::Polygons(s) => render_section1_in(s, None, settings, frame, progress),
            BuiltScene::FittedPolygons(s, fit) => {
                render_section1_in(s, Some(*fit), settings, frame, progress)
            }
            BuiltScene::Texels(t) => render_section2(t, settings, progress),
            BuiltScene::Volumes(v) => render_section3(v, settings, progress),
            BuiltScene::Landscape(l) => render_landscape(l, settings, progress),
        }
    }
}

/// The work bound: a setting that would make more samples than this on one
/// crossing of one texel box or texcell (`step`, `shadow-step`) is refused
/// before any ray. The defaults make about 10²; the converged references of
/// the trade-off sweeps about 10³; beyond 10⁶ a render of a built-in scene
/// takes hours.
pub const MAX_SAMPLES_PER_CROSSING: f64 = 1e6;

impl BuiltScene {
    /// The largest number of samples one crossing of one box can take with
    /// `settings`, as `(samples, knob)`: a box's bounding diagonal over its
    /// step (`step × ` its smallest voxel edge for texels and texcells,
    /// `shadow-step × ` it for §2 shadow rays). `None` without media.
    pub fn samples_per_crossing(&self, settings: &Settings) -> Option<(f64, &'static str)> {
        let mut worst: Option<(f64, &'static str)> = None;
        let mut consider = |n: f64, knob: &'static str| {
            let n = if n.is_finite() { n } else { f64::INFINITY };
            if worst.is_none_or(|(w, _)| n > w) {
                worst = Some((n, knob));
            }
        };
        if let Some(t) = self.texels() {
            for b in &t.boxes {
                let Some(grid) = t.grids.get(b.grid) else {
                    continue;
                };
                let a = b.aabb();
                let diag = (a.hi - a.lo).length() as f64;
                let e = b.smallest_voxel_edge(grid) as f64;
                consider(diag / (settings.step as f64 * e), "step");
                consider(diag / (settings.shadow_step as f64 * e), "shadow-step");
            }
        }
        if let Some(v) = self.volumes() {
            for c in &v.cells {
                let Some(vol) = v.volumes.get(c.volume) else {
                    continue;
                };
                let a = c.aabb();
                let diag = (a.hi - a.lo).length() as f64;
                let edges =
                    [c.axes.x_axis, c.axes.y_axis, c.axes.z_axis].map(|x| x.length() as f64);
                let e = edges[0].min(edges[1]).min(edges[2]) / vol.levels[0].n as f64;
                consider(diag / (settings.step as f64 * e), "step");
            }
        }
        worst
    }

    /// Refuse `settings` whose [`BuiltScene::samples_per_crossing`] is over
    /// [`MAX_SAMPLES_PER_CROSSING`], naming the knob that makes it large.
    pub fn check_work(&self, settings: &Settings) -> Result<(), Error> {
        if settings.cylinders {
            return Ok(());
        }
        match self.samples_per_crossing(settings) {
            Some((n, knob)) if !(n <= MAX_SAMPLES_PER_CROSSING) => {
                let value = if knob == "step" {
                    settings.step
                } else {
                    settings.shadow_step
                };
                Err(Error::BadSetting {
                    key: String::from(knob),
                    value: format!("{value}"),
                    reason: format!(
                        "it makes about {n:.1e} samples on one crossing of one box (the limit is {MAX_SAMPLES_PER_CROSSING:.0e}); raise `{knob}`"
                    ),
                })
            }
            _ => Ok(()),
        }
    }
}

/// Everything one render gives.
#[derive(Clone, Debug, PartialEq)]
pub struct Render {
    /// The scene as built (at the sampled size when supersampling).
    pub scene: BuiltScene,
    /// Every stage; with `supersample = N > 1`, `final` is the box filter of
    /// `final-samples` and the other stages keep the sampled size.
    pub stages: Vec<Stage>,
}

/// What [`render`] tells its `progress` callback as it goes
/// (`spec/architecture.md`, "Progress"). In order: [`Progress::Built`]
/// once; then, for each pass, its [`Progress::Work`] events, each followed
/// by the [`Progress::StageDone`] of the stages the pass finished. Ignoring
/// them costs one call per row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Progress {
    /// The scene is built and passed the work bound; no stage has begun.
    Built,
    /// `done` of `total` units of the pass `pass` are finished: rows of the
    /// image (or of the SZ-buffer) for the ray loops and the shadow mask,
    /// triangles for §1's raster passes. `total` is fixed before the pass
    /// begins and is above 0; `done` rises by at least 1 from one event to
    /// the next and its last value is `total`; at most one event per row
    /// of the pass's target.
    Work {
        /// The pass ([`crate::stages::SECTION1_PASSES`], `shade`).
        pass: &'static str,
        /// Units finished.
        done: u64,
        /// Units in the pass.
        total: u64,
        /// `rows` or `triangles`.
        unit: &'static str,
    },
    /// The stage of this name (one of the technique's stage list) is
    /// finished; stages finish in their list's order.
    StageDone(&'static str),
}

/// Render the built-in scene `name` with `settings`: the scene is built at
/// the sampled size (`supersample` × `width`, `height`), every stage of its
/// technique rendered (after the work bound, [`BuiltScene::check_work`]),
/// and `final` box-filtered back to `width × height`
/// (`spec/decisions.md`, supersampling). `progress` hears the [`Progress`]
/// events: [`Progress::Built`], then each pass's work (at the sampled size)
/// and each stage as it is done. The events never change the result.
pub fn render(
    name: &str,
    settings: &Settings,
    progress: &mut dyn FnMut(Progress),
) -> Result<Render, Error> {
    render_in(name, settings, &mut Frame::new(), progress)
}

/// [`render`] on the buffers `frame` kept from earlier frames, as a GL
/// program keeps its framebuffers from frame to frame: give a render's
/// stages back with [`Frame::recycle`] and the next render reuses their
/// allocations (`spec/architecture.md`, "What a frame keeps"). The same
/// stages, to the bit, as [`render`].
pub fn render_in(
    name: &str,
    settings: &Settings,
    frame: &mut Frame,
    progress: &mut dyn FnMut(Progress),
) -> Result<Render, Error> {
    let sampled = settings.sampled()?;
    let scene = BuiltScene::build(name, &sampled)?;
    render_built(
        scene,
        settings,
        &sampled,
        &scenes::default_settings(name)?,
        frame,
        progress,
    )
}

/// The part [`render`] and [`render_authored`] share: the work bounds of
/// `scene` (built at `sampled`; knobs suggested against `defaults`), every
/// stage of its technique, `final` box-filtered back to `settings`' size.
fn render_built(
    scene: BuiltScene,
    settings: &Settings,
    sampled: &Settings,
    defaults: &Settings,
    frame: &mut Frame,
    progress: &mut dyn FnMut(Progress),
) -> Result<Render, Error> {
    scene.check_work(sampled)?;
    crate::work::check(&scene, settings, sampled, defaults)?;
    sampled.check_light_cache_memory(scene.texel_boxes())?;
    progress(Progress::Built);
    let stages = scene.stages_in(sampled, frame, progress)?;
    let stages = resolve_supersample(
        stages,
        settings.supersample,
        settings.width,
        settings.height,
    )?;
    Ok(Render { scene, stages })
}

/// Render an authored scene (scene format 2, [`crate::scenes::authored`])
/// with `settings` as [`render`] renders a built-in one: built at the
/// sampled size, the work bounds checked (knobs suggested against
/// [`Settings::default`]), every stage of its technique, `final`
/// box-filtered back.
pub fn render_authored(
    scene: &crate::scenes::authored::Authored,
    settings: &Settings,
    progress: &mut dyn FnMut(Progress),
) -> Result<Render, Error> {
    render_authored_in(scene, settings, &mut Frame::new(), progress)
}

/// [`render_authored`] on the buffers `frame` kept from earlier frames
/// (as [`render_in`]).
pub fn render_authored_in(
    scene: &crate::scenes::authored::Authored,
    settings: &Settings,
    frame: &mut Frame,
    progress: &mut dyn FnMut(Progress),
) -> Result<Render, Error> {
    let sampled = settings.sampled()?;
    let built = crate::scenes::authored::build(scene, &sampled)?;
    render_built(
        built,
        settings,
        &sampled,
        &Settings::default(),
        frame,
        progress,
    )
}
