//! `sim-proc tune-autopilot`: drive the grid of auto-pilot controllers over
//! the training towns and choose one by the stated objective
//! (docs/sim.md, "Tuning the auto-pilot").

use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;

use super::CliError;
use sim::town::Town;
use sim::tuning::{grid, score_all, Candidate, Objective, TownScore};

#[derive(Debug, clap::Args)]
pub struct TuneArgs {
    /// Towns to tune on, comma-separated: the training towns only
    /// (docs/protocol.md), never a validation or test town.
    #[arg(long, value_delimiter = ',', default_value = "town1,town4")]
    pub towns: Vec<String>,
    /// Also write every row as CSV.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Worker threads (default: the machine's cores).
    #[arg(long)]
    pub jobs: Option<usize>,
}

type Row = (Candidate, Vec<TownScore>);

pub fn run_tune(args: &TuneArgs) -> Result<(), CliError> {
    let towns: Vec<Arc<Town>> = args.towns.iter().map(|t| Town::from_spec(t).map(Arc::new)).collect::<Result<_, _>>()?;
    let candidates = grid();
    let jobs = args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())).max(1);
    let scores = score_all(&towns, &candidates, jobs)?;
    let rows: Vec<Row> = candidates.iter().copied().zip(scores.iter().cloned()).collect();
    let objective = Objective::default();
    let chosen = objective.choose(&scores);
    let names: Vec<&str> = args.towns.iter().map(String::as_str).collect();
    println!(
        "| controller | {} | admitted | turn step (sum) |",
        names.iter().map(|t| format!("{t}: completed, > 0.9, turn step, jumps/100, max dist")).collect::<Vec<_>>().join(" | ")
    );
    println!("|---|{}---|---|", "---|".repeat(names.len()));
    for (i, (c, s)) in rows.iter().enumerate() {
        let cells: Vec<String> = s
            .iter()
            .map(|t| {
                format!(
                    "{}/{}, {:.2} %, {:.4}, {:.1}, {:.2} m",
                    t.completed,
                    t.segments,
                    100.0 * t.above_0_9,
                    t.turn_step,
                    t.jumps_per_100,
                    t.max_route_distance
                )
            })
            .collect();
        let mark = if Some(i) == chosen { " **chosen**" } else { "" };
        println!("| {}{mark} | {} | {} | {:.4} |", c.label(), cells.join(" | "), if objective.admits(s) { "yes" } else { "no" }, objective.cost(s));
    }
    if let Some(path) = &args.csv {
        let write_err = |source| CliError::Write { path: path.clone(), source };
        let mut f = std::io::BufWriter::new(std::fs::File::create(path).map_err(write_err)?);
        writeln!(f, "planner,lookahead_m,kp,kd,ki,town,segments,completed,frames,above_0_9,turn_step,jumps_per_100,max_route_distance,turn_p50,turn_p90,turn_p99,turn_max").map_err(write_err)?;
        for (c, s) in &rows {
            for t in s {
                writeln!(
                    f,
                    "{:?},{},{},{},{},{},{},{},{},{:.5},{:.5},{:.2},{:.3},{:.3},{:.3},{:.3},{:.3}",
                    c.planner,
                    c.world().lookahead(),
                    c.lateral.kp,
                    c.lateral.kd,
                    c.lateral.ki,
                    t.town,
                    t.segments,
                    t.completed,
                    t.frames,
                    t.above_0_9,
                    t.turn_step,
                    t.jumps_per_100,
                    t.max_route_distance,
                    t.turns.p50,
                    t.turns.p90,
                    t.turns.p99,
                    t.turns.max
                )
                .map_err(write_err)?;
            }
        }
        f.flush().map_err(write_err)?;
    }
    match chosen {
        Some(i) => println!("chosen: {}", rows[i].0.label()),
        None => println!("chosen: none (no controller meets every bound)"),
    }
    Ok(())
}
