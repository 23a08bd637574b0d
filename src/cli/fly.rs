//! `wingfarm fly FLIGHT --out DIR` (or `--resume DIR`): synthesize the flight along the scene's
//! path wingbeat after wingbeat ([`wingfarm::synth`]) and write into DIR `checkpoint.json` at the
//! start, after every accepted wingbeat `wingbeats.json` and `checkpoint.json` (atomically), and
//! at the end (complete, failed, stopped or interrupted) the flight outputs of the verified f64
//! flight (the start alone when no wingbeat was accepted).
//!
//! Exit status: 0 when the flight is complete or `--max-wingbeats` is reached; 1 when the bird
//! cannot follow the path (the partial flight is written) or on I/O errors; 2 for invalid scene
//! settings or a checkpoint that does not match the scene; 130 when interrupted (Ctrl-C).

use std::path::{Path, PathBuf};

use serde_json::json;
use wingfarm::export::atomic::write_atomic;
use wingfarm::optimize::GenerationReport;
use wingfarm::scene::Flight;
use wingfarm::synth::{
    Accepted, CHECKPOINT_FILE, Checkpoint, FlightEnd, FlightObserver, FlightProgress, Synth,
    SynthError, SynthSettings, backend_kind, checkpoint::CHECKPOINT_FORMAT, scene_digest,
};

use super::CliError;
use super::progress::Progress;
use super::synth_args::{SynthArgs, interrupt_flag};

/// File name of the per-wingbeat log in the output folder.
pub const WINGBEATS_FILE: &str = "wingbeats.json";

/// Arguments of `fly`.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(flatten)]
    pub synth: SynthArgs,
    /// Output folder (created if missing; must not hold a flight already).
    #[arg(long, value_name = "DIR", required_unless_present = "resume")]
    pub out: Option<PathBuf>,
    /// Continue the stopped flight in DIR from its last accepted wingbeat (same scene, settings
    /// and backend).
    #[arg(long, value_name = "DIR", conflicts_with = "out")]
    pub resume: Option<PathBuf>,
    /// Stop after N wingbeats in all (resumed ones included), N ≥ 1.
    #[arg(long, value_name = "N", value_parser = super::values::at_least_one)]
    pub max_wingbeats: Option<usize>,
    /// Fly with this wingbeat database's interpolating controller: no optimizer runs, each
    /// wingbeat is interpolated from the nearest entries and simulated once on the f64 reference.
    #[arg(long, value_name = "DB.sqlite")]
    pub controller: Option<PathBuf>,
    /// With --controller: optimize each wingbeat (the scene's or --budget's evaluations, on
    /// --backend) starting from the controller's interpolated parameters instead of the previous
    /// wingbeat's (a carried proposal is re-centred there).
    #[arg(long, requires = "controller")]
    pub refine: bool,
    /// With --controller: fly the interpolated wingbeat, or the best (lowest verified E) of it
    /// and the k neighbours' own wingbeats, each simulated on the f64 reference from the start
    /// (k + 1 simulations per wingbeat; still no optimizer).
    #[arg(
        long,
        value_enum,
        default_value = "interpolated",
        requires = "controller",
        conflicts_with = "refine"
    )]
    pub select: wingfarm::db::controller::Select,
    #[command(flatten)]
    pub interp: super::db::InterpArgs,
    /// A velocity impulse on the trunk, T:VX,VY,VZ (s; m/s, world), applied at the start of the
    /// first wingbeat at or after T (repeatable).
    #[arg(long, value_name = "T:VX,VY,VZ", value_parser = parse_push)]
    pub push: Vec<wingfarm::synth::Push>,
}

fn parse_push(text: &str) -> Result<wingfarm::synth::Push, String> {
    let bad = || format!("--push {text}: expected T:VX,VY,VZ (s; m/s, world)");
    let (t, v) = text.split_once(':').ok_or_else(bad)?;
    let t: f64 = t.trim().parse().map_err(|_| bad())?;
    let v: Vec<f64> = v
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    match v[..] {
        [x, y, z] if t.is_finite() && v.iter().all(|c| c.is_finite()) => {
            Ok(wingfarm::synth::Push { t, dv: [x, y, z] })
        }
        _ => Err(bad()),
    }
}

/// What `fly` keeps writing as the flight goes.
struct Output<'a> {
    dir: &'a Path,
    flight: &'a Flight,
    settings: &'a SynthSettings,
    backend: &'a str,
    digest: &'a str,
    progress: Progress,
    /// Whether the once-per-flight extrapolation warning was printed.
    warned: bool,
    pushes: &'a [wingfarm::synth::Push],
}

impl Output<'_> {
    fn checkpoint(&self, progress: &FlightProgress) -> Checkpoint {
        Checkpoint {
            format: CHECKPOINT_FORMAT.into(),
            flight: self.flight.file.display().to_string(),
            scene_digest: self.digest.into(),
            backend: self.backend.into(),
            settings: self.settings.clone(),
            progress: progress.clone(),
        }
    }

    /// `wingbeats.json`: the run, its state (`running` or how it ended), one entry per accepted
    /// wingbeat, and the timings apart (`timing`), so that two runs compare without them.
    fn write_wingbeats(
        &self,
        progress: &FlightProgress,
        end: Option<&FlightEnd>,
    ) -> std::io::Result<()> {
        self.write_wingbeats_with(progress, end, &[])
    }

    /// [`Self::write_wingbeats`] with more top-level fields (the flight's `summary` and
    /// `timing_total`, written once the record is built).
    fn write_wingbeats_with(
        &self,
        progress: &FlightProgress,
        end: Option<&FlightEnd>,
        extra: &[(&str, serde_json::Value)],
    ) -> std::io::Result<()> {
        let mut doc = json!({
            "flight": self.flight.file.display().to_string(),
            "bird": self.flight.flyer.model.name,
            "backend": self.backend,
            "scene_digest": self.digest,
            "settings": self.settings,
            "path_length": self.flight.path.length(),
            "pushes": self.pushes,
            "end": end.map_or(json!({ "status": "running" }), |e| json!(e)),
            "wingbeats": progress.wingbeats,
            "timing": progress.timing,
        });
        for (key, value) in extra {
            doc[*key] = value.clone();
        }
        let text = serde_json::to_string_pretty(&doc).map_err(std::io::Error::other)?;
        write_atomic(
            &self.dir.join(WINGBEATS_FILE),
            format!("{text}\n").as_bytes(),
        )
    }
}

impl FlightObserver for Output<'_> {
    fn wingbeat_started(&mut self, index: usize) {
        self.progress.start(index);
    }

    fn generation(&mut self, index: usize, report: &GenerationReport) {
        self.progress.generation(index, report);
    }

    fn wingbeat_accepted(
        &mut self,
        progress: &FlightProgress,
        accepted: &Accepted,
    ) -> Result<(), SynthError> {
        self.progress.accepted(accepted);
        if let Some(outside) = accepted
            .controller
            .as_ref()
            .and_then(|c| c["extrapolated"].as_array())
            .filter(|a| !a.is_empty())
            && !self.warned
        {
            self.warned = true;
            let names: Vec<&str> = outside.iter().filter_map(|v| v.as_str()).collect();
            eprintln!(
                "warning: wingbeat {}: the state lies outside the database's box ({}); the \
                 controller extrapolates (recorded per wingbeat in wingbeats.json)",
                accepted.index,
                names.join(", ")
            );
        }
        let io = |e: std::io::Error| SynthError::Output(e.to_string());
        // The log first, then the checkpoint: a checkpoint never runs ahead of the log.
        self.write_wingbeats(progress, None).map_err(io)?;
        self.checkpoint(progress).write(self.dir).map_err(io)
    }
}

/// The checkpoint in `dir`, checked against the scene, settings and backend of this run.
fn resume_from(
    dir: &Path,
    flight: &Flight,
    args: &SynthArgs,
    digest: &str,
    backend: &str,
) -> Result<Checkpoint, CliError> {
    let c = Checkpoint::read(dir).map_err(|e| match e {
        wingfarm::synth::CheckpointError::Read { .. } => CliError::Other(e.into()),
        wingfarm::synth::CheckpointError::Format { .. } => CliError::Input(e.to_string()),
    })?;
    let path = dir.join(CHECKPOINT_FILE);
    if c.scene_digest != digest {
        return Err(CliError::Input(format!(
            "{}: the flight was flown with another version of the scene (flight {}, digest {}; \
             {} now has digest {digest}): resume with the unchanged scene or start anew with --out",
            path.display(),
            c.flight,
            c.scene_digest,
            flight.file.display()
        )));
    }
    if c.backend != backend {
        return Err(CliError::Input(format!(
            "{}: the flight was optimized on backend `{}`, this run scores on `{backend}`: results \
             would differ; resume with the same --backend/--adapter",
            path.display(),
            c.backend
        )));
    }
    let overridden = args.apply(&c.settings)?;
    if overridden != c.settings {
        return Err(CliError::Input(format!(
            "{}: --seed/--method/--population/--budget differ from the stopped flight's settings \
             (seed {}, method {:?}): resume without them or with the same values",
            path.display(),
            c.settings.seed,
            c.settings.method
        )));
    }
    Ok(c)
}

/// Runs `fly`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let started = std::time::Instant::now();
    let flight = args.synth.load()?;
    args.interp.check()?;
    let db = match &args.controller {
        Some(path) => {
            let db = args.interp.open(path)?;
            db.check_bird(&flight).map_err(super::db::db_error)?;
            Some(db)
        }
        None => None,
    };
    let mut controller = db.as_ref().map(|db| {
        let mut c =
            wingfarm::db::DbController::new(db, &flight, args.interp.k, args.interp.interpolation);
        c.select = args.select;
        c
    });
    // A controlled flight scores nothing on a backend (no GPU is set up for it) unless it
    // refines the controller's decisions.
    let mut evaluator = match &controller {
        Some(_) if !args.refine => {
            wingfarm::farm::BatchEvaluator::cpu(wingfarm::farm::evaluator::Precision::F64)
        }
        _ => args.synth.evaluator()?,
    };
    let backend = match (&args.controller, &controller) {
        (Some(path), Some(c)) => {
            let select = match c.select {
                wingfarm::db::controller::Select::Interpolated => "",
                wingfarm::db::controller::Select::Best => ", best of k + 1 simulated",
            };
            let decides = format!(
                "controller {} (k = {}, {:?}{select})",
                path.display(),
                c.k,
                c.interpolation
            )
            .to_lowercase();
            if args.refine {
                format!("{decides} refined on {}", backend_kind(&evaluator))
            } else {
                decides
            }
        }
        _ => backend_kind(&evaluator),
    };
    let digest = scene_digest(&flight)
        .map_err(|e| CliError::Other(anyhow::anyhow!("cannot read the scene's files: {e}")))?;
    let (dir, settings, mut progress) = match (&args.resume, &args.out) {
        (Some(dir), _) => {
            let c = resume_from(dir, &flight, &args.synth, &digest, &backend)?;
            eprintln!(
                "resuming {} from wingbeat {} (t = {:.3} s)",
                dir.display(),
                c.progress.wingbeats.len(),
                c.progress.next.t_start
            );
            (dir.clone(), c.settings, c.progress)
        }
        (None, Some(dir)) => {
            std::fs::create_dir_all(dir).map_err(|e| {
                CliError::Other(anyhow::anyhow!("cannot create {}: {e}", dir.display()))
            })?;
            if dir.join(CHECKPOINT_FILE).exists() {
                return Err(CliError::Other(anyhow::anyhow!(
                    "{} already holds a flight: continue it with --resume {} or choose another --out",
                    dir.display(),
                    dir.display()
                )));
            }
            let settings = args.synth.apply(&flight.optimize)?;
            (dir.clone(), settings, FlightProgress::start(&flight))
        }
        (None, None) => unreachable!("clap requires --out or --resume"),
    };
    eprintln!(
        "flying {} ({}) on {}, seed {}, path {:.1} m",
        flight.file.display(),
        flight.flyer.model.name,
        if controller.is_some() && !args.refine {
            backend.clone()
        } else {
            evaluator.describe()
        },
        settings.seed,
        flight.path.length()
    );
    let stop = interrupt_flag();
    let mut output = Output {
        dir: &dir,
        flight: &flight,
        settings: &settings,
        backend: &backend,
        digest: &digest,
        progress: Progress::new(),
        warned: false,
        pushes: &args.push,
    };
    // A new flight's checkpoint at once, so that a flight stopped in its first wingbeat (before
    // any wingbeat writes one) resumes too, from its start.
    if args.resume.is_none() {
        output.checkpoint(&progress).write(&dir)?;
    }
    let mut synth = Synth::new(&flight, &settings, &mut evaluator, Some(stop));
    synth.controller = controller
        .as_mut()
        .map(|c| c as &mut dyn wingfarm::synth::Controller);
    synth.refine = args.refine;
    synth.pushes = args.push.clone();
    let end = synth.fly(&mut progress, args.max_wingbeats, &mut output);
    output.progress.clear();
    let end = end.map_err(|e| CliError::Other(e.into()))?;
    output.write_wingbeats(&progress, Some(&end))?;
    let record = synth
        .record(&progress)
        .map_err(|e| CliError::Other(e.into()))?;
    let written = super::flight_outputs::write(&dir, &flight, &record)?;
    let deviation = record.path_deviation(&flight.flyer.model, &flight.path);
    let wall_s = started.elapsed().as_secs_f64();
    let totals = [
        ("summary", summary(&progress, deviation)),
        ("timing_total", timing_total(&progress, wall_s)),
    ];
    output.write_wingbeats_with(&progress, Some(&end), &totals)?;
    let n = progress.wingbeats.len();
    let deviation = deviation.map_or(String::new(), |d| {
        format!(
            "; off the path: mean {:.2} m, max {:.2} m (t = {:.2} s)",
            d.mean_m, d.max_m, d.t_max
        )
    });
    let done = format!(
        "{n} wingbeats, t = 0 .. {:.3} s{deviation}; {wall_s:.0} s wall, written to {} ({})",
        progress.wingbeats.last().map_or(0.0, |w| w.t_end),
        dir.display(),
        written.join(", ")
    );
    match end {
        FlightEnd::Complete => super::emit(&format!("flight complete: {done}\n")),
        FlightEnd::MaxWingbeats => super::emit(&format!(
            "stopped at --max-wingbeats: {done}\ncontinue with: {}\n",
            resume_command(std::env::args().skip(1), &dir)
        )),
        FlightEnd::CannotFollow { message } => Err(CliError::Other(anyhow::anyhow!(
            "{message}\npartial flight: {done}"
        ))),
        FlightEnd::Interrupted => Err(CliError::Interrupted(format!(
            "interrupted: {done}\ncontinue with: {}",
            resume_command(std::env::args().skip(1), &dir)
        ))),
    }
}

/// The command that continues this run: its own arguments (`args`, without the program) with
/// `--out`/`--resume DIR` replaced by `--resume dir` and `--max-wingbeats N` dropped, so that the
/// backend, the controller and its options are named again (a resume checks them against the
/// checkpoint).
fn resume_command(mut args: impl Iterator<Item = String>, dir: &Path) -> String {
    let quote = |a: &str| {
        let plain = a
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./:=,+@%".contains(c));
        if plain && !a.is_empty() {
            a.to_string()
        } else {
            format!("'{}'", a.replace('\'', r"'\''"))
        }
    };
    let mut words = vec!["wingfarm".to_string()];
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" | "--resume" | "--max-wingbeats" => {
                args.next();
            }
            _ if ["--out=", "--resume=", "--max-wingbeats="]
                .iter()
                .any(|p| a.starts_with(p)) => {}
            _ => words.push(quote(&a)),
        }
    }
    words.push("--resume".into());
    words.push(quote(&dir.display().to_string()));
    words.join(" ")
}

/// The `summary` of `wingbeats.json`: how far the verified flight stayed from the path, the
/// verified E per wingbeat (mean, max; null before the first wingbeat ends) and the evaluations
/// of all wingbeats (resumed ones included).
fn summary(
    progress: &FlightProgress,
    deviation: Option<wingfarm::export::PathDeviation>,
) -> serde_json::Value {
    let energies: Vec<f64> = progress
        .wingbeats
        .iter()
        .map(|w| w.verified.energy)
        .collect();
    let n = energies.len() as f64;
    let (mean, max) = if energies.is_empty() {
        (None, None)
    } else {
        (
            Some(energies.iter().sum::<f64>() / n),
            Some(energies.iter().copied().fold(f64::NEG_INFINITY, f64::max)),
        )
    };
    json!({
        "wingbeats": progress.wingbeats.len(),
        "flight_time_s": progress.wingbeats.last().map_or(0.0, |w| w.t_end),
        "path_deviation": deviation,
        "verified_energy_mean": mean,
        "verified_energy_max": max,
        "evaluations": progress.wingbeats.iter().map(|w| w.evaluations).sum::<usize>(),
    })
}

/// The `timing_total` of `wingbeats.json` (apart from `summary`, as `timing` is apart from the
/// wingbeats, so that two runs compare without their wall times): the wingbeats' optimizing and
/// verifying time (resumed ones included) and this run's wall time.
fn timing_total(progress: &FlightProgress, run_wall_s: f64) -> serde_json::Value {
    json!({
        "wingbeats_wall_s": progress.timing.iter().map(|t| t.wall_s).sum::<f64>(),
        "run_wall_s": run_wall_s,
    })
}

#[cfg(test)]
mod tests {
    use super::resume_command;
    use std::path::Path;

    #[test]
    fn the_resume_command_names_the_run_s_options_again() {
        let args = [
            "fly",
            "f.toml",
            "--controller",
            "db.sqlite",
            "--refine",
            "--backend",
            "cpu",
            "--max-wingbeats",
            "3",
            "--out",
            "out dir",
        ];
        assert_eq!(
            resume_command(args.iter().map(|a| a.to_string()), Path::new("out dir")),
            "wingfarm fly f.toml --controller db.sqlite --refine --backend cpu --resume 'out dir'"
        );
        let args = ["fly", "f.toml", "--max-wingbeats=2", "--resume=d"];
        assert_eq!(
            resume_command(args.iter().map(|a| a.to_string()), Path::new("d")),
            "wingfarm fly f.toml --resume d"
        );
    }
}
