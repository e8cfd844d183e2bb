//! `vitrum paper`: the whole case study in one command — the nominal OCP,
//! the robust tube, and the three controllers in closed loop under noise —
//! writing `montecarlo.json`, the paper's figures and a report
//! (`report.md`, and `report.html` with the figures inlined, readable
//! offline).

use crate::controllers::{
    ControllerKind, first_nominal, first_tube, nominal_controller, tube_controller,
};
use crate::figures::{self, Bundle, Figure, Pose, PoseFigure};
use crate::report::write;
use crate::scenario_file::{ScenarioCommand, load_scenario, run_on_its_model};
use crate::simulate::{summary_json, with_progress};
use crate::{nominal, paper_report, robust};
use clap::Args;
use serde_json::{Map, Value};
use std::path::PathBuf;
use std::time::Instant;
use vitrum::Model;
use vitrum::closed_loop::{ClosedLoop, Noise, Run, Summary, campaign};
use vitrum::ocp::{NominalSolution, OcpSpec};
use vitrum::scenario::{MpcTable, Scenario};
use vitrum::tube::zero_order::{ZeroOrder, ZeroOrderSettings, tube_backoffs};

/// Arguments of `vitrum paper`.
#[derive(Args)]
pub struct PaperArgs {
    /// The scenario file (TOML) with a `[robust]` table; default: the
    /// built-in youBot + glass case study.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Directory for montecarlo.json, the figures and the report.
    #[arg(long, default_value = "out/paper")]
    out: PathBuf,
    /// Runs of each MPC's campaign (nominal and robust).
    #[arg(long, default_value_t = 200)]
    mpc_runs: usize,
    /// Runs of the tube law's campaign.
    #[arg(long, default_value_t = 10_000)]
    tube_runs: usize,
    /// Run k of every campaign draws its noise from seed + k.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

/// Runs drawn in the figures, per campaign.
const DRAWN_RUNS: usize = 20;

/// One controller's campaign.
pub struct Campaign {
    /// Which controller.
    pub kind: ControllerKind,
    /// Its statistics.
    pub summary: Summary,
    /// The first [`DRAWN_RUNS`] runs, with their trajectories.
    pub drawn: Vec<Run>,
    /// Wall time of the campaign (s).
    pub seconds: f64,
}

/// What the report states: the two plans and the three campaigns.
pub struct CaseStudy<'a> {
    /// The scenario's file, if not the built-in one.
    pub source: Option<&'a str>,
    /// The model's measures ([`vitrum::Model::measure_names`]).
    pub measure_names: &'a [vitrum::Name],
    /// The nominal optimum.
    pub nominal: &'a NominalSolution,
    /// The robust tube (zero-order scheme).
    pub tube: &'a ZeroOrder,
    /// Nominal MPC, robust MPC, tube law.
    pub campaigns: &'a [Campaign],
    /// Wall time of the whole command (s).
    pub seconds: f64,
}

/// Runs `vitrum paper`.
pub fn run(args: &PaperArgs) -> Result<(), String> {
    run_on_its_model(&load_scenario(args.scenario.as_deref())?, None, args)
}

impl ScenarioCommand for PaperArgs {
    fn run<M: Model + Clone + 'static>(&self, model: M, scenario: &Scenario) -> Result<(), String> {
        paper(model, scenario, self)
    }
}

fn paper<M: Model + Sync>(
    mut model: M,
    scenario: &Scenario,
    args: &PaperArgs,
) -> Result<(), String> {
    let clock = Instant::now();
    let (spec, settings) = scenario
        .resolve_robust(&mut model)
        .map_err(|e| e.to_string())?;
    std::fs::create_dir_all(&args.out)
        .map_err(|e| format!("cannot create `{}`: {e}", args.out.display()))?;
    let nominal = first_nominal(&model, &spec, &settings)?;
    eprintln!("  T* = {:.6} s", nominal.time);
    let tube = first_tube(&model, &spec, &settings)?;
    eprintln!("  T = {:.6} s", tube.nominal.time);
    let campaigns = [
        (ControllerKind::Nominal, args.mpc_runs),
        (ControllerKind::Robust, args.mpc_runs),
        (ControllerKind::Tube, args.tube_runs),
    ]
    .into_iter()
    .map(|(kind, runs)| {
        let run = Trial {
            model: &model,
            spec: &spec,
            settings: &settings,
            nominal: &nominal,
            tube: &tube,
            seed: args.seed,
            mpc: &scenario.mpc,
        };
        run.campaign(kind, runs)
    })
    .collect::<Result<Vec<_>, String>>()?;

    let mut written = Vec::new();
    let mut montecarlo = Map::new();
    for (c, key) in campaigns
        .iter()
        .zip(["nominal_mpc", "robust_mpc", "tube_law"])
    {
        let keys = summary_json(&c.summary, &Noise::MIXED);
        let first: Map<String, Value> = (keys.as_object().expect("an object").iter())
            .take(6)
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        montecarlo.insert(key.into(), Value::Object(first));
    }
    let path = args.out.join("montecarlo.json");
    let text =
        serde_json::to_string_pretty(&Value::Object(montecarlo)).map_err(|e| e.to_string())?;
    write(&path, &(text + "\n"))?;
    written.push(path);
    if let Some(run) = campaigns[1].drawn.first() {
        written.extend(figures::render(&fig2(&model, run), &args.out, "fig2_arm")?);
    }
    for (stem, figure) in paper_figures(&model, &spec, &nominal, &tube, &campaigns) {
        written.extend(figures::render(&figure, &args.out, stem)?);
    }
    let study = CaseStudy {
        source: scenario.source_path(),
        measure_names: model.measure_names(),
        nominal: &nominal,
        tube: &tube,
        campaigns: &campaigns,
        seconds: clock.elapsed().as_secs_f64(),
    };
    written.extend(paper_report::write_report(&study, &args.out)?);
    for c in &campaigns {
        let s = &c.summary;
        println!(
            "{}: {} runs, {} violated a path constraint ({} the strain), {} left the tube; max σ/τ = {:.4}; T median {:.6} s ({:.0} s)",
            c.kind.name(),
            s.runs,
            s.violating_runs,
            s.piece_violating_runs,
            s.tube_escapes,
            s.max_measure_ratio,
            s.arrival[1],
            c.seconds
        );
    }
    let files: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
    println!("wrote {}", files.join(", "));
    Ok(())
}

/// What every campaign shares.
struct Trial<'a, M: Model> {
    model: &'a M,
    spec: &'a OcpSpec,
    settings: &'a ZeroOrderSettings,
    nominal: &'a NominalSolution,
    tube: &'a ZeroOrder,
    seed: u64,
    mpc: &'a MpcTable,
}

impl<M: Model + Sync> Trial<'_, M> {
    /// `runs` runs of `kind` under mixed noise, the first [`DRAWN_RUNS`]
    /// with their trajectories.
    fn campaign(&self, kind: ControllerKind, runs: usize) -> Result<Campaign, String> {
        let (controller, step) = match kind {
            ControllerKind::Nominal => {
                nominal_controller(self.model, self.spec, self.settings, self.nominal, self.mpc)
            }
            _ => tube_controller(
                kind,
                self.model,
                self.spec,
                self.settings,
                self.tube,
                self.mpc,
            )?,
        };
        let mut plant = ClosedLoop::new(
            self.model,
            self.spec,
            &self.settings.disturbance,
            self.settings.substeps,
            step,
        )
        .ok_or("Q_w is not positive definite or s₀ is not fully given")?;
        eprintln!("{} in closed loop, {runs} runs …", kind.name());
        let clock = Instant::now();
        let noises = &Noise::MIXED;
        let drawn_runs = runs.min(DRAWN_RUNS);
        let (drawn, others) = with_progress(runs, |tick| {
            plant.record = true;
            let drawn = campaign(
                &plant,
                &controller,
                noises,
                0..drawn_runs,
                self.seed,
                |_| tick(),
            );
            plant.record = false;
            let others = campaign(
                &plant,
                &controller,
                noises,
                drawn_runs..runs,
                self.seed,
                |_| tick(),
            );
            (drawn, others)
        });
        let seconds = clock.elapsed().as_secs_f64();
        let all: Vec<Run> = drawn.iter().cloned().chain(others).collect();
        Ok(Campaign {
            kind,
            summary: Summary::of(&all),
            drawn,
            seconds,
        })
    }
}

/// Fig. 3 (the strains of the nominal plan and of the nominal MPC in closed
/// loop, against τ) and Fig. 4 (the robust tube's strain band with the
/// tube law's closed-loop strains).
fn paper_figures<M: Model>(
    model: &M,
    spec: &OcpSpec,
    nominal: &NominalSolution,
    tube: &ZeroOrder,
    campaigns: &[Campaign],
) -> Vec<(&'static str, Figure)> {
    let mut out = Vec::new();
    let strains = |runs: &[Run], name: &str, series: &dyn Fn(usize) -> usize| -> Vec<Bundle> {
        (0..model.measure_names().len())
            .map(|k| Bundle {
                name: format!(
                    "{name}, {} runs ({})",
                    runs.len(),
                    crate::report::pretty(&model.measure_names()[k])
                ),
                series: series(k),
                curves: runs.iter().map(|r| measure_curve(model, r, k)).collect(),
            })
            .collect()
    };
    if let Some(mut fig3) = nominal::figures_of(model, nominal).pop().map(|(_, f)| f) {
        fig3.caption =
            "Fig. 3: strains of the nominal plan and of the nominal MPC under noise".into();
        fig3.bundles = strains(&campaigns[0].drawn, "nominal MPC", &|k| k);
        out.push(("fig3_sigma", fig3));
    }
    if let Some(t) = &tube.tube {
        let backoffs = tube_backoffs(model, spec, t, &tube.law);
        if let Some((_, mut fig4)) = robust::figures_of(model, t, &backoffs).into_iter().next() {
            fig4.caption =
                "Fig. 4: the robust tube's strain band and the tube law under noise".into();
            // Three series per measure: the centre and the two band edges.
            fig4.bundles = strains(&campaigns[2].drawn, "tube law", &|k| 3 * k);
            out.push(("fig4_sigma", fig4));
        }
    }
    out
}

/// Fig. 2: the arm and its payload at four instants (start, a third, two
/// thirds, end) of a recorded closed-loop run.
fn fig2<M: Model>(model: &M, run: &Run) -> PoseFigure {
    let end = run.trajectory.last().map_or(0.0, |(t, _)| *t);
    let poses = (0..4)
        .filter_map(|k| {
            let at = end * k as f64 / 3.0;
            let (t, s) = run
                .trajectory
                .iter()
                .min_by(|a, b| (a.0 - at).abs().total_cmp(&(b.0 - at).abs()))?;
            Some(pose(model, *t, s))
        })
        .collect();
    PoseFigure {
        caption: format!(
            "Fig. 2: the arm and the plate in one run of the robust MPC ({:?})",
            run.noise
        ),
        poses,
    }
}

/// The model at state s as drawn: from the origin through every body's
/// centre of gravity, and the edges of every box payload.
fn pose<M: Model>(model: &M, t: f64, s: &[f64]) -> Pose {
    let mut p = vec![0.0; 3 * model.n_points()];
    model.points(s, &vec![0.0; model.nw()], &mut p);
    let at = |k: usize| [p[3 * k], p[3 * k + 1], p[3 * k + 2]];
    let centres = model.n_points() - 8 * model.payload_names().len();
    let mut chain = vec![[0.0; 3]];
    chain.extend((0..centres).map(at));
    // Corner 4a + 2b + c of a box; an edge joins corners one bit apart.
    let edges = (0..model.payload_names().len())
        .flat_map(|b| {
            let corner = move |i: usize| at(centres + 8 * b + i);
            (0..8usize).flat_map(move |i| {
                [1, 2, 4]
                    .into_iter()
                    .filter(move |bit| i & bit == 0)
                    .map(move |bit| [corner(i), corner(i | bit)])
            })
        })
        .collect();
    Pose {
        name: format!("t = {t:.3} s"),
        chain,
        edges,
    }
}

/// Measure k of a recorded run against time, in kPa when its bound is of
/// that size (as the figures of the plans).
fn measure_curve<M: Model>(model: &M, run: &Run, k: usize) -> Vec<(f64, f64)> {
    let w0 = vec![0.0; model.nw()];
    let mut bounds = vec![0.0; model.measure_names().len()];
    model.measure_bounds(&vec![0.0; model.ns()], &w0, &mut bounds);
    let scale = if bounds.iter().any(|b| b.abs() >= 1e3) {
        1e-3
    } else {
        1.0
    };
    let mut m = vec![0.0; model.measure_names().len()];
    run.trajectory
        .iter()
        .map(|(t, s)| {
            model.measures(s, &w0, &mut m);
            (*t, scale * m[k])
        })
        .collect()
}
