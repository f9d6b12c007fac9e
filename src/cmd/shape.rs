//! `catbench shape`: the catenary between two points — its parameter, lowest
//! point, whether the vertex lies between the ends, sag, the force of the
//! cable on each end, and optionally the sampled curve — as text or JSON
//! (which adds the lowest point's Jacobian). With `--load`, the exact loaded
//! catenary (a point load on a sliding or fixed hook): the same quantities,
//! plus the hook and its arc length from A.

use anyhow::{Context, bail};
use catenary::{Catenary, Compact, G, Load, LoadedShape, Shape, Vec3};

use crate::cli::Global;
use crate::cmd::load_args;

const EXAMPLES: &str = "Examples:
  catbench shape --a 0,-0.4,1 --b 0,0.4,1.2 --length 2                # forces per unit weight (w = 1 N/m)
  catbench shape --a 0,-0.4,1 --b 0,0.4,1.2 --length 2 --mass 0.056   # forces in newtons
  catbench shape --a=-1,0,1 --b 1,0,1 --length 3 --points 20 --json
  catbench shape --a 0,-0.3,1 --b 0,0.3,1 --length 2 --mass 0.0076 --load 0.02            # sliding hook
  catbench shape --a 0,-0.3,1 --b 0,0.3,1 --length 2 --mass 0.0076 --load 0.02 --hook fixed:0.6 --json

Forces are those the cable exerts on the body at each end. Ends a cable length
or more apart (taut or impossible) exit with code 2.";

/// Arguments of `catbench shape`.
#[derive(clap::Args, Debug)]
#[command(after_help = EXAMPLES)]
pub struct ShapeArgs {
    /// End A, metres, as X,Y,Z (world frame, z up).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_point, allow_hyphen_values = true)]
    pub a: Vec3,
    /// End B, metres, as X,Y,Z.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_point, allow_hyphen_values = true)]
    pub b: Vec3,
    /// Cable length ℓ, metres.
    #[arg(long, value_name = "METRES", allow_negative_numbers = true)]
    pub length: f64,
    /// Cable mass, kilograms: forces in newtons. Without it, forces are per
    /// unit weight per length (w = 1 N/m; multiply by m g/ℓ for newtons).
    #[arg(long, value_name = "KG", allow_negative_numbers = true)]
    pub mass: Option<f64>,
    /// Also print N points along the cable from A to B (N ≥ 2): the ends and
    /// the lowest point among them, equally spaced in arc length on each
    /// side of the vertex (3 at least when the vertex lies inside).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(2..=100_000))]
    pub points: Option<u32>,
    /// A point load on the cable, kilograms (needs --mass): the exact loaded catenary.
    #[arg(long, value_name = "KG", allow_negative_numbers = true, requires = "mass")]
    pub load: Option<f64>,
    /// How the load hangs: `sliding` (a frictionless ring, at the lowest point)
    /// or `fixed:L1` (fixed at arc length L1 metres from A, in (0, ℓ)).
    #[arg(long, value_name = "sliding|fixed:L1", default_value = "sliding", requires = "load")]
    pub hook: String,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// "X,Y,Z" → a point; one clear message otherwise.
fn parse_point(text: &str) -> Result<Vec3, String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("expected X,Y,Z (three comma-separated numbers), got {text:?}"));
    }
    let mut v = [0.0; 3];
    for (slot, part) in v.iter_mut().zip(&parts) {
        let x: f64 = part.parse().map_err(|_| format!("{part:?} is not a number (in {text:?})"))?;
        if !x.is_finite() {
            return Err(format!("{part:?} is not finite (in {text:?})"));
        }
        *slot = x;
    }
    Ok(Vec3::from(v))
}

pub fn run(args: ShapeArgs, _global: &Global) -> anyhow::Result<()> {
    // Without a mass, choose m so that w = m g/ℓ = 1: forces per unit weight.
    let mass = args.mass.unwrap_or(args.length / G);
    let cable = Catenary { length: args.length, mass };
    if let Some(kg) = args.load {
        return run_loaded(&args, &cable, kg);
    }
    let shape = cable.between(&args.a, &args.b).with_context(|| inputs(&args))?;
    tracing::debug!(a = shape.a, "catenary solved");
    let points = args.points.map(|n| shape.sample(n as usize));
    let unit = if args.mass.is_some() { "N" } else { "per unit weight (w = 1 N/m)" };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&analysis::shape::as_json(&cable, &shape, args.mass.is_some(), points.as_deref()))?);
    } else {
        print_text(&shape, unit, points.as_deref());
    }
    Ok(())
}

/// The flags that fix the geometry, for an error's context:
/// `--a X,Y,Z --b X,Y,Z --length L [--mass KG]`, numbers compact.
fn inputs(args: &ShapeArgs) -> String {
    let point = |v: &Vec3| format!("{},{},{}", Compact(v.x), Compact(v.y), Compact(v.z));
    let mass = args.mass.map_or(String::new(), |m| format!(" --mass {}", Compact(m)));
    format!("--a {} --b {} --length {}{mass}", point(&args.a), point(&args.b), Compact(args.length))
}

/// `--load`: the loaded catenary.
fn run_loaded(args: &ShapeArgs, cable: &Catenary, kg: f64) -> anyhow::Result<()> {
    let mass = load_args::check_mass("--load", kg)?;
    if !(cable.mass.is_finite() && cable.mass > 0.0) {
        bail!("--mass {}: a load needs a cable of positive mass (a massless cable with a load is two straight segments)", Compact(cable.mass));
    }
    let hook = load_args::parse_hook(&args.hook, args.length)?;
    let load = Load { mass, hook };
    let shape = cable.between_loaded(&args.a, &args.b, &load).with_context(|| inputs(args))?;
    tracing::debug!(a = shape.a, iterations = shape.iterations, "loaded catenary solved");
    let points = args.points.map(|n| shape.sample(n as usize));
    if args.json {
        println!("{}", serde_json::to_string_pretty(&analysis::shape::loaded_json(cable, &load, &shape, points.as_deref()))?);
    } else {
        print_loaded_text(&load, &shape, points.as_deref());
    }
    Ok(())
}

fn print_loaded_text(load: &Load, shape: &LoadedShape, points: Option<&[Vec3]>) {
    println!("a              {:.12} m", Compact(shape.a));
    println!("load           {} kg on a {} hook", Compact(load.mass), load.hook.kind());
    println!("hook           {} m, {:.12} m along the cable from A", fmt3(&shape.hook), Compact(shape.hook_arc_length));
    println!("lowest point   {} m{}", fmt3(&shape.lowest_point), if shape.lowest_point == shape.hook { " (the hook)" } else { "" });
    println!("sag            {:.12} m below the higher end", Compact(shape.end_a.z.max(shape.end_b.z) - shape.lowest_point.z));
    println!("force on A     {} N", fmt3(&shape.force_a));
    println!("force on B     {} N", fmt3(&shape.force_b));
    if let Some(points) = points {
        println!("points ({}, along the cable through the hook, m):", points.len());
        for p in points {
            println!("  {:.9} {:.9} {:.9}", Compact(p.x), Compact(p.y), Compact(p.z));
        }
    }
}

fn fmt3(v: &Vec3) -> String {
    // `+ 0.0` prints −0 as 0; `Compact` keeps a huge coordinate short.
    format!("({:.9}, {:.9}, {:.9})", Compact(v.x + 0.0), Compact(v.y + 0.0), Compact(v.z + 0.0))
}

fn print_text(shape: &Shape, unit: &str, points: Option<&[Vec3]>) {
    println!("a              {:.12} m", Compact(shape.a));
    println!("lowest point   {} m", fmt3(&shape.lowest_point));
    println!("vertex inside  {}", if shape.vertex_inside { "yes" } else { "no (the lowest point is the lower end)" });
    println!("vertex         {} m", fmt3(&shape.vertex));
    println!("sag            {:.12} m below the higher end", Compact(shape.sag));
    println!("force on A     {} {unit}", fmt3(&shape.force_a));
    println!("force on B     {} {unit}", fmt3(&shape.force_b));
    if let Some(points) = points {
        println!("points ({}, along the cable through the ends and the lowest point, m):", points.len());
        for p in points {
            println!("  {:.9} {:.9} {:.9}", Compact(p.x), Compact(p.y), Compact(p.z));
        }
    }
}
