//! `mixrank diagnose`: the sampler's convergence, the MAP and the query search checked.

use std::sync::Arc;

use anyhow::{bail, Context, Result};

use crate::cli::DiagnoseArgs;
use mixrank::bench;
use mixrank::dataset;
use mixrank::diagnose::{diagnose, DiagnoseConfig, Diagnostics};
use mixrank::query::Method;

use super::{out, out_text, where_is_the_set};

pub(super) fn diagnose_command(args: DiagnoseArgs) -> Result<()> {
    let config = DiagnoseConfig {
        random_queries: args.random_queries,
        ..DiagnoseConfig::default()
    };
    let mut rng = mixrank::rng::seeded(args.seed);
    // Which learner of a study session is checked, for the heading.
    let mut learner = String::new();
    let (set, engine) = match (&args.session, &args.dataset) {
        (Some(path), _) => {
            use mixrank::session::{load_dataset_for, SessionEngines, SessionStore};
            let file = SessionStore::read(path)?;
            let set = load_dataset_for(path, &file, None)
                .map_err(|e| where_is_the_set(e, path, false, false))?;
            file.check_against(path, &set)?;
            let set = Arc::new(set);
            let engines = SessionEngines::from_file(set.clone(), &file)?;
            let (method, engine) = engines
                .engines()
                .find(|(_, method, e)| *method == Method::InfoGain && !e.answers().is_empty())
                .or_else(|| engines.engines().find(|(_, _, e)| !e.answers().is_empty()))
                .map(|(_, method, e)| (method, e.clone()))
                .with_context(|| format!("{}: no answered query to diagnose", path.display()))?;
            if file.config.study {
                learner = format!(
                    " · the study's {method} learner (its own answers, of {} in the session)",
                    file.held()
                );
            }
            (set, engine)
        }
        (None, Some(name)) => {
            let set = Arc::new(dataset::load(name)?);
            if args.learner.sampler == mixrank::inference::Sampler::Allocations {
                // Refused before the learner's history is simulated, not after.
                bail!(
                    "--sampler allocations: diagnose traces the paper's and the elliptical \
                     sampler's chains (the allocation sweeps keep no trace to compute R̂ from)"
                );
            }
            let engine_config = super::checked_learner(
                crate::cli::Modes::Fixed(args.modes),
                &crate::cli::AutoArgs::default(),
                &args.learner,
            )?;
            let shown = set.source.display().to_string();
            for warning in engine_config
                .validate(set.len())
                .with_context(|| format!("cannot diagnose {shown}"))?
            {
                eprintln!("{warning}");
            }
            let features = Arc::new(set.features(&set.standardizer()));
            let (engine, state) =
                bench::simulated_engine(features, &engine_config, args.history, args.seed)
                    .with_context(|| {
                        format!("cannot diagnose {shown} with --history {}", args.history)
                    })?;
            rng = state;
            (set, engine)
        }
        (None, None) => bail!("name a --session or a --dataset"),
    };
    let d = diagnose(&engine, &set.feature_names, &config, &mut rng).with_context(|| {
        match &args.session {
            // The settings come from the file, not from flags the user typed.
            Some(path) => format!(
                "{}: the session's learner, as stored in it, cannot be diagnosed",
                path.display()
            ),
            None => "cannot diagnose this learner".to_string(),
        }
    })?;
    if args.json {
        out!("{}", serde_json::to_string(&d)?);
    } else {
        out!(
            "{}: {} answers{learner} · N = {} chains × {} steps",
            set.name,
            d.answers,
            d.chains,
            d.steps
        );
        let departures = engine.config().departures();
        if !departures.is_empty() {
            out!("learner: {}", departures.join(" · "));
        }
        out_text!("{}", diagnostics_text(&d, true));
    }
    Ok(())
}

/// The diagnostics as text; `every` lists every parameter, else the worst few.
/// The split-R̂ below which chains count as mixed (the usual reading's threshold).
const RHAT_MIXED: f64 = 1.1;

pub(super) fn diagnostics_text(d: &Diagnostics, every: bool) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "sampler           split-R̂ worst {:.3} · ESS lowest {:.0} of {} draws · acceptance {:.3} (chains {:.3} to {:.3}, median {:.3})",
        d.worst_split_rhat,
        d.min_ess,
        d.chains * (d.steps - d.steps / 2),
        d.acceptance.overall,
        d.acceptance.min,
        d.acceptance.max,
        d.acceptance.median
    );
    if d.worst_split_rhat > RHAT_MIXED {
        // Read as "not converged", this would condemn the paper's sampler, which never asks
        // a chain to mix: it keeps each chain's last state, spread by their starts.
        let _ = writeln!(
            s,
            "                  R̂ above {RHAT_MIXED}: each chain stays near where it went, so the samples are \
             the chains' end states, spread by their different starts (the scheme of the \
             paper's multi-chain sampler), not draws of one mixing chain; \
             docs/engine.md#diagnostics"
        );
    }
    let mut worst: Vec<&mixrank::diagnose::ParameterCheck> = d.parameters.iter().collect();
    worst.sort_by(|a, b| b.split_rhat.total_cmp(&a.split_rhat));
    let shown = if every {
        worst.len()
    } else {
        worst.len().min(3)
    };
    for p in &worst[..shown] {
        let _ = writeln!(
            s,
            "  {} split-R̂ {:>7.3}   ESS {:>7.0}",
            mixrank::text::pad_to_width(&p.name, 40),
            p.split_rhat,
            p.ess
        );
    }
    let norms = |v: &[f64]| {
        v.iter()
            .map(|n| format!("{n:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let _ = writeln!(
        s,
        "MAP               ln posterior {:.3}; a 50 × 1000-step search {:.3} (short by {:.3}); ‖ω‖ {} vs {}",
        d.map.ln_posterior,
        d.map.long_ln_posterior,
        d.map.shortfall,
        norms(&d.map.omega_norms),
        norms(&d.map.long_omega_norms)
    );
    let _ = writeln!(
        s,
        "query             information {:.3} nats; {} random queries: best {:.3}, mean {:.3}; {} of them below the chosen",
        d.query.chosen,
        d.query.random_queries,
        d.query.random_best,
        d.query.random_mean,
        // A count, not a rounded share: 499 of 500 must not read as 100%.
        (d.query.share_below_chosen * d.query.random_queries as f64).round()
    );
    if d.query.random_best <= 1e-9 && d.query.chosen <= 1e-9 {
        let _ = writeln!(
            s,
            "                  no query carries information: the items do not differ in any \
             feature the model sees (constant features?), so no answer can tell rewards apart"
        );
    } else if d.query.share_below_chosen < 0.5 && d.query.random_best > d.query.chosen {
        let _ = writeln!(
            s,
            "                  most random queries score above the chosen one: the search found a \
             poor query here (its estimate is noisy with few answers; docs/engine.md#diagnostics)"
        );
    }
    // A set with fewer items than features has many: the first few tell the story.
    const SHOWN: usize = 3;
    let blind = &d.blind_directions;
    let shown = if blind.len() > SHOWN + 1 {
        SHOWN
    } else {
        blind.len()
    };
    for direction in &blind[..shown] {
        let _ = writeln!(
            s,
            "blind direction   {} (standardised features)",
            direction.text()
        );
    }
    if shown < blind.len() {
        let _ = writeln!(
            s,
            "                  and {} more blind directions (all in --json)",
            blind.len() - shown
        );
    }
    if !blind.is_empty() {
        let _ = writeln!(
            s,
            "                  every item has the same value along these, so no ranking informs the reward there: its posterior stays the prior \
             (n items span at most n - 1 directions: fewer items than features leave the rest blind)"
        );
    }
    s
}
