//! `traco-sumo nets`: list the bundled scenarios, generate their networks, draw or
//! describe a network.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;

use anyhow::Context;
use clap::{Args, Subcommand};
use traco_sumo::scenario::bundled::{self, BUNDLED};
use traco_sumo::scenario::{draw, generate, Scenario};

use super::net_arg;

/// Generate, draw or describe SUMO networks.
#[derive(Debug, Args)]
pub struct NetsArgs {
    #[command(subcommand)]
    pub command: NetsCommand,
}

#[derive(Debug, Subcommand)]
pub enum NetsCommand {
    /// List the scenarios built into the binary (usable as `--net NAME` from any folder).
    List,
    /// Write the four scenario networks (.net.xml, .sumocfg, .add.xml) with netconvert.
    Generate {
        /// Output folder.
        #[arg(long, default_value = "sumo_nets")]
        out: PathBuf,
    },
    /// Render a network with its spawn slots, destinations and zones to a PNG.
    Draw {
        /// The network: a bundled scenario's name or a .net.xml file.
        net: PathBuf,
        /// The PNG to write.
        #[arg(short, long)]
        output: PathBuf,
        /// A scenario config (TOML); default: built in for the four, generic otherwise.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Picture width in pixels.
        #[arg(long, default_value_t = 1400)]
        width: u32,
    },
    /// Print the resolved scenario of a network (agents, spawn slots, routes, zones).
    Info {
        /// The network: a bundled scenario's name or a .net.xml file.
        net: PathBuf,
        /// A scenario config (TOML); default: built in for the four, generic otherwise.
        #[arg(long)]
        config: Option<PathBuf>,
    },
}

pub fn run(args: NetsArgs) -> anyhow::Result<()> {
    match args.command {
        NetsCommand::List => {
            // A closed pipe (`| head`) is not worth a panic: write once, ignore the error.
            let _ = std::io::stdout().lock().write_all(list().as_bytes());
            Ok(())
        }
        NetsCommand::Generate { out } => {
            for path in generate::generate_all(&out).context("generating the scenario networks")? {
                println!("wrote {}", path.display());
            }
            Ok(())
        }
        NetsCommand::Draw {
            net,
            output,
            config,
            width,
        } => {
            let scenario = Scenario::load(&net_arg::net_file(&net)?, config.as_deref())?;
            draw::draw_png(&scenario, &output, width)?;
            println!("wrote {}", output.display());
            Ok(())
        }
        NetsCommand::Info { net, config } => {
            let s = Scenario::load(&net_arg::net_file(&net)?, config.as_deref())?;
            // A closed pipe (`| head`) is not worth a panic: write once, ignore the error.
            let _ = std::io::stdout().lock().write_all(describe(&s).as_bytes());
            Ok(())
        }
    }
}

/// The bundled scenarios: name, agents, one line each, and where their files go.
fn list() -> String {
    let mut out = format!("{:<14} {:>6}  description\n", "name", "agents");
    for net in &BUNDLED {
        let agents = net.agents().map_or("-".to_string(), |a| a.to_string());
        let _ = writeln!(
            out,
            "{:<14} {agents:>6}  {}",
            net.kind.name(),
            net.description
        );
    }
    let _ = writeln!(
        out,
        "\nuse: traco-sumo train --net NAME (from any folder; an existing file of that name wins)\n\
         files (.net.xml, .add.xml, .sumocfg) are written when first used, to {}",
        bundled::cache_dir().display()
    );
    out
}

/// A readable summary of a resolved scenario.
fn describe(s: &Scenario) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{}: {} agents, horizon {} steps, {} spawn slots",
        s.kind.name(),
        s.agents,
        s.horizon,
        s.slot_count()
    );
    for r in &s.spawn_roads {
        let _ = writeln!(
            out,
            "  spawn {} ({} slots) -> {} destinations",
            r.edge,
            r.slots.len(),
            r.destinations.len()
        );
        for d in &r.destinations {
            let _ = writeln!(
                out,
                "    {} : {} ({:.1} m)",
                d.edge,
                d.route.edges.join(" "),
                d.route.length
            );
        }
    }
    if let Some(t) = &s.toll {
        for (e, a) in t.edges.iter().zip(&t.areas) {
            let _ = writeln!(
                out,
                "  toll block {e}: centre ({:.2}, {:.2}), {:.2} m long, {:.2} m wide; stay >= {} steps, limit {} m/s",
                a.centre.x, a.centre.y, a.length, a.width, t.min_stay_steps, t.speed_limit
            );
        }
    }
    for o in &s.obstacles {
        let r = &o.rect;
        let _ = writeln!(
            out,
            "  obstacle {}: centre ({:.2}, {:.2}), {:.2} x {:.2} m",
            o.id, r.centre.x, r.centre.y, r.length, r.width
        );
    }
    for p in &s.parking_spaces {
        let r = &p.rect;
        let _ = writeln!(
            out,
            "  space {}: in {} out {}, centre ({:.2}, {:.2}), {:.2} x {:.2} m",
            p.id, p.enter_edge, p.leave_edge, r.centre.x, r.centre.y, r.length, r.width
        );
    }
    out
}
