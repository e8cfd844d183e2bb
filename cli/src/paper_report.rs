//! The report of `vitrum paper`: `report.md`, and `report.html` rendered
//! from it with every figure's SVG inlined, so that one file reads offline.

use crate::controllers::ControllerKind;
use crate::paper::CaseStudy;
use crate::report::{pretty, write};
use pulldown_cmark::{Event, Parser, Tag, TagEnd, html};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use vitrum::closed_loop::Summary;

/// The paper's numbers (its Section V and Figs. 3, 4).
const PAPER_NOMINAL_T: f64 = 0.2135;
const PAPER_ROBUST_T: f64 = 0.2346;

/// Writes `dir/report.md` and `dir/report.html`; returns both paths.
pub fn write_report(study: &CaseStudy, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let markdown = markdown(study);
    let md = dir.join("report.md");
    write(&md, &markdown)?;
    let page = dir.join("report.html");
    write(&page, &html_page(&markdown, dir)?)?;
    Ok(vec![md, page])
}

fn markdown(study: &CaseStudy) -> String {
    let (nominal, robust) = (study.nominal.time, study.tube.nominal.time);
    let price = |t: f64| format!("{:+.2} %", 100.0 * (t / nominal - 1.0));
    let of = |kind: ControllerKind| study.campaigns.iter().find(|c| c.kind == kind);
    let mut out = String::new();
    let source = study
        .source
        .unwrap_or("the built-in case study, models/youbot_glass.toml");
    writeln!(
        out,
        "# Vitrum's case study: a KUKA youBot carrying a glass plate\n\n\
         Made by `vitrum paper` from {source} in {:.0} s. The plate must not \
         break: its strains σx, σy stay below τ while the arm turns from its \
         start pose to its target in minimum time, under process noise \
         w(t) ∈ W = E(0, Q_w) on the joint rates.\n",
        study.seconds
    )
    .unwrap();

    writeln!(out, "## The two plans\n").unwrap();
    writeln!(out, "| problem | T (s) | price |\n|---|---:|---:|").unwrap();
    writeln!(out, "| nominal time-optimal OCP (7) | {nominal:.6} | — |").unwrap();
    writeln!(
        out,
        "| robust tube (zero-order scheme, LQR feedback) | {robust:.6} | {} |\n",
        price(robust)
    )
    .unwrap();

    writeln!(
        out,
        "## In closed loop under noise\n\n\
         Every run draws w(t) ∈ W from one of seven kinds of noise in turn \
         (uniform in W switching every 1, 5 or 25 integrator steps, on the \
         boundary of W every 1 or 10, and two greedy adversaries: one pushing \
         out of the tube, one pushing the most active strain piece); run k \
         is seeded by seed + k. The plant is the nonlinear model integrated \
         by an adaptive Dormand–Prince scheme, and every path constraint is \
         checked at every tube substep.\n"
    )
    .unwrap();
    writeln!(
        out,
        "| controller | runs | violating runs | of them the strain | tube escapes | max σ/τ | T median (s) | re-plan s (median) |\n\
         |---|---:|---:|---:|---:|---:|---:|---:|"
    )
    .unwrap();
    for c in study.campaigns {
        let s = &c.summary;
        let escapes = match c.kind {
            ControllerKind::Nominal => "—".to_owned(),
            _ => s.tube_escapes.to_string(),
        };
        let solve = match c.kind {
            ControllerKind::Tube => "—".to_owned(),
            _ => format!("{:.3}", s.solve_seconds[0]),
        };
        writeln!(
            out,
            "| {} | {} | {} | {} | {escapes} | {:.4} | {:.6} | {solve} |",
            label(c.kind),
            s.runs,
            s.violating_runs,
            s.piece_violating_runs,
            s.max_measure_ratio,
            s.arrival[1],
        )
        .unwrap();
    }
    writeln!(out).unwrap();

    writeln!(out, "## Figures\n").unwrap();
    writeln!(
        out,
        "![Fig. 2: the arm and the plate in one run of the robust MPC](fig2_arm.svg)\n\n\
         ![Fig. 3: the strains of the nominal plan and of the nominal MPC under noise](fig3_sigma.svg)\n\n\
         ![Fig. 4: the robust tube's strain band and the tube law under noise](fig4_sigma.svg)\n"
    )
    .unwrap();

    writeln!(out, "## The paper beside Vitrum\n").unwrap();
    writeln!(
        out,
        "| quantity | paper | Vitrum | why |\n|---|---|---|---|"
    )
    .unwrap();
    writeln!(
        out,
        "| nominal T* | {PAPER_NOMINAL_T} s | {nominal:.4} s | With Table I's torque-rate limit k_L = 20 N·m/s and the plate's inertia about joint 1, a rest-to-rest turn of π/2 takes about 0.81 s; 0.2135 s would need a 54 times smaller inertia or k_L ≈ 1100 N·m/s (docs/reproduction.md). |"
    )
    .unwrap();
    writeln!(
        out,
        "| robust T | {PAPER_ROBUST_T} s | {robust:.4} s | The same time scale as the nominal T*. |"
    )
    .unwrap();
    writeln!(
        out,
        "| price of robustness | {:+.1} % | {} | Against Q_w = 0.0625 I here (the paper: 0.25 I, for which this scenario's terminal ellipsoid is out of reach of LQR feedback with \\|v\\| ≤ 20). |",
        100.0 * (PAPER_ROBUST_T / PAPER_NOMINAL_T - 1.0),
        price(robust)
    )
    .unwrap();
    let peak = |k: usize| study.nominal.between_nodes.measures[k].max * 1e-3;
    let peaks: Vec<String> = (0..study.nominal.between_nodes.measures.len())
        .map(|k| format!("{} {:.1} kPa", pretty(&study.measure_names[k]), peak(k)))
        .collect();
    writeln!(
        out,
        "| peak strains of the nominal plan (Fig. 3) | about 40 against a line at 45, no unit | {} against τ = 45 kPa | The plate of Table I is strained by tens of kPa, so τ = 45 kPa (Table I prints 45 MPa, at which the strain can never bind; docs/reproduction.md). |",
        peaks.join(", ")
    )
    .unwrap();
    if let Some(c) = of(ControllerKind::Nominal) {
        writeln!(
            out,
            "| nominal MPC under noise | breaks the glass for some noise | {} of {} runs exceed τ (max σ/τ = {:.3}) | Reproduced: each plan runs the strain at τ, so any noise can push it over. |",
            c.summary.piece_violating_runs, c.summary.runs, c.summary.max_measure_ratio
        )
        .unwrap();
    }
    for kind in [ControllerKind::Robust, ControllerKind::Tube] {
        if let Some(c) = of(kind) {
            writeln!(
                out,
                "| {} under noise | never breaks the glass | {} of {} runs violate a constraint, {} leave their tube (max σ/τ = {:.3}) | {} |",
                label(kind),
                c.summary.violating_runs,
                c.summary.runs,
                c.summary.tube_escapes,
                c.summary.max_measure_ratio,
                robust_verdict(&c.summary)
            )
            .unwrap();
        }
    }
    out
}

/// What a robust campaign shows: the claim holds only if no run violates a
/// constraint or leaves its tube.
fn robust_verdict(s: &Summary) -> String {
    if s.violating_runs == 0 && s.tube_escapes == 0 {
        return "Reproduced: every law applied is that of a tube that contains every trajectory for every w(t) ∈ W.".into();
    }
    let kinds = [
        ("the strain", s.piece_violating_runs),
        ("θ", s.theta_violating_runs),
        ("θ̇", s.theta_dot_violating_runs),
        ("u", s.torque_violating_runs),
        ("v", s.input_violating_runs),
    ];
    let violated: Vec<String> = (kinds.iter())
        .filter(|(_, n)| *n > 0)
        .map(|(what, n)| format!("{what} in {n}"))
        .collect();
    let glass = if s.piece_violating_runs == 0 {
        "The glass never breaks, but"
    } else {
        "Not reproduced:"
    };
    format!(
        "{glass} runs violate {} and {} leave their tube. A tube holds its constraints at its RK4 samples only; between them the state can cross a bound (docs/closed_loop.md).",
        if violated.is_empty() {
            "nothing".into()
        } else {
            violated.join(", ")
        },
        s.tube_escapes
    )
}

fn label(kind: ControllerKind) -> &'static str {
    match kind {
        ControllerKind::Nominal => "nominal MPC",
        ControllerKind::Robust => "robust tube MPC",
        ControllerKind::Tube => "tube law (no re-plans)",
    }
}

/// `markdown` as a standalone HTML page, with each image that names an
/// SVG file in `dir` replaced by that SVG.
fn html_page(markdown: &str, dir: &Path) -> Result<String, String> {
    let mut events = Vec::new();
    let mut in_image = false;
    for event in Parser::new_ext(markdown, pulldown_cmark::Options::ENABLE_TABLES) {
        match event {
            Event::Start(Tag::Image { dest_url, .. }) if dest_url.ends_with(".svg") => {
                let path = dir.join(dest_url.as_ref());
                let svg = std::fs::read_to_string(&path)
                    .map_err(|e| format!("cannot read `{}`: {e}", path.display()))?;
                events.push(Event::Html(svg.into()));
                in_image = true;
            }
            Event::End(TagEnd::Image) if in_image => in_image = false,
            // The alternative text of an inlined image.
            _ if in_image => {}
            other => events.push(other),
        }
    }
    let mut body = String::new();
    html::push_html(&mut body, events.into_iter());
    Ok(format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <title>Vitrum's case study</title>\n<style>\n\
         body {{ font-family: sans-serif; max-width: 60em; margin: 2em auto; padding: 0 1em; }}\n\
         table {{ border-collapse: collapse; }}\n\
         th, td {{ border: 1px solid #ccc; padding: 0.3em 0.6em; }}\n\
         svg {{ max-width: 100%; height: auto; }}\n\
         </style>\n</head>\n<body>\n{body}</body>\n</html>\n"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_robust_verdict_follows_the_counts() {
        let mut s = Summary::of(&[]);
        assert!(robust_verdict(&s).starts_with("Reproduced"));
        (s.violating_runs, s.theta_violating_runs) = (1, 1);
        let verdict = robust_verdict(&s);
        assert!(
            verdict.starts_with("The glass never breaks, but runs violate θ in 1 and 0 leave"),
            "{verdict}"
        );
        s.piece_violating_runs = 1;
        assert!(
            robust_verdict(&s).starts_with("Not reproduced: runs violate the strain in 1, θ in 1")
        );
    }
}
