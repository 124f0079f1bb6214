//! `mixrank fit`: one mixture learned from the sessions of several annotators.

use std::sync::Arc;

use anyhow::{bail, Context, Result};

use crate::cli::{FitArgs, FitModel, Modes};
use mixrank::fsutil::{check_not_an_input, check_writable_file, write_atomic};

use super::{out, where_is_the_set};

pub(super) fn fit_command(args: FitArgs) -> Result<()> {
    use mixrank::fit::{fit, modes_posterior, AutoModesConfig, FitConfig, PoolModel};
    use mixrank::session::{SessionEngines, SessionStore};
    if let Some(out) = &args.out {
        check_not_an_input("--out", out, &args.sessions)?;
        check_writable_file(out)?;
    }
    // Each session is one annotator: the same file twice would count one person twice.
    // A file is known by its device and inode, so hard links and symbolic links are caught.
    let mut seen = std::collections::HashMap::new();
    for p in &args.sessions {
        use std::os::unix::fs::MetadataExt;
        let key = std::fs::metadata(p)
            .map(|m| (m.dev(), m.ino(), std::path::PathBuf::new()))
            .unwrap_or_else(|_| (0, 0, p.clone()));
        if let Some(earlier) = seen.insert(key, p) {
            bail!(
                "{} and {} are the same session file: each session counts as one annotator",
                earlier.display(),
                p.display()
            );
        }
    }
    let files = args
        .sessions
        .iter()
        .map(|p| SessionStore::read(p).map(|f| (p.clone(), f)))
        .collect::<mixrank::Result<Vec<_>>>()?;
    for (path, file) in &files {
        if let Some(holder) = SessionStore::held_elsewhere(path) {
            eprintln!(
                "note: {} is open in mixrank annotate ({holder}): fitting the {} saved so far",
                path.display(),
                mixrank::text::count(file.queries.len(), "query")
            );
        }
    }
    // A copy of a session, resumed or not, is a second path to the same annotator: created at
    // the same moment with the same seed, and the same answers from the first on (a copy
    // resumed apart, from a backup or by two people, differs only after them).
    for (i, (a_path, a)) in files.iter().enumerate() {
        for (b_path, b) in &files[i + 1..] {
            let shared = a
                .queries
                .iter()
                .zip(&b.queries)
                .take_while(|(x, y)| x == y)
                .count();
            if shared > 0 && (&a.created, a.config.seed) == (&b.created, b.config.seed) {
                let how = if shared == a.queries.len().min(b.queries.len()) {
                    "hold the same answers, query by query, as far as both go".to_string()
                } else {
                    format!(
                        "share their first {} (then differ)",
                        mixrank::text::count(shared, "answer")
                    )
                };
                bail!(
                    "{} and {} {how}, and began as one session (created {}, seed {}): a copy \
                     of one session counts one annotator twice",
                    a_path.display(),
                    b_path.display(),
                    a.created,
                    a.config.seed
                );
            }
        }
    }
    let (first_path, first) = &files[0];
    for (path, file) in &files[1..] {
        if file.dataset.name != first.dataset.name
            || file.dataset.content_hash != first.dataset.content_hash
        {
            if file.dataset.name == first.dataset.name {
                bail!(
                    "{} and {} are sessions of set `{}` on two versions of its features: fit \
                     pools sessions of one set (`mixrank rebase --sessions FILE...` moves \
                     sessions onto the set's current features)",
                    first_path.display(),
                    path.display(),
                    file.dataset.name,
                );
            }
            bail!(
                "{} is a session of set `{}` and {} of set `{}`: fit pools sessions of one set",
                first_path.display(),
                first.dataset.name,
                path.display(),
                file.dataset.name,
            );
        }
    }
    // Every session names the same set, but maybe at different places (made on different
    // machines): the first place that holds those features serves them all.
    let set = files
        .iter()
        .find_map(|(path, file)| {
            mixrank::session::load_dataset_for(path, file, None)
                .ok()
                .filter(|set| set.content_hash() == first.dataset.content_hash)
        })
        .map_or_else(
            || {
                mixrank::session::load_dataset_for(first_path, first, None)
                    .map_err(|e| where_is_the_set(e, first_path, false, false))
            },
            Ok,
        )?;
    let set = Arc::new(set);
    let mut annotators = Vec::with_capacity(files.len());
    for (path, file) in &files {
        file.check_against(path, &set)?;
        let learner = SessionEngines::new(set.clone(), file.config.clone())?;
        let answers = file
            .queries
            .iter()
            .map(|q| learner.answer_of(q))
            .collect::<mixrank::Result<Vec<_>>>()
            .with_context(|| format!("reading the answers of {}", path.display()))?;
        annotators.push(answers);
    }
    if annotators.iter().flatten().all(|a| a.ranking.is_empty()) {
        let names: Vec<String> = files.iter().map(|(p, _)| p.display().to_string()).collect();
        bail!(
            "{}: {} no ranking to learn from (only skipped queries, or none)",
            names.join(", "),
            if names.len() == 1 { "holds" } else { "hold" }
        );
    }
    let features = set.features(&first.standardizer);
    let model = match args.model {
        FitModel::Annotator => PoolModel::PerAnnotator,
        FitModel::Ranking => PoolModel::PerRanking,
    };
    let started = std::time::Instant::now();
    args.auto
        .check_used(args.modes == Modes::Auto)
        .map_err(anyhow::Error::msg)?;
    let (modes, modes_in_use) = match args.modes {
        Modes::Fixed(m) => (m, None),
        Modes::Auto => {
            let auto = AutoModesConfig {
                max_modes: args.auto.max_modes,
                sparse: args.auto.sparse(),
                ..AutoModesConfig::default()
            };
            let posterior = modes_posterior(
                &features,
                &annotators,
                model,
                &FitConfig::default().prior,
                &auto,
                args.seed,
            )?;
            let m = mixrank::inference::most_probable_modes(&posterior);
            let shares: Vec<String> = posterior
                .iter()
                .enumerate()
                .map(|(m, p)| format!("{}: {p:.2}", m + 1))
                .collect();
            out!(
                "modes in use (posterior, up to {}): {} → fitting M = {m}",
                args.auto.max_modes,
                shares.join(", ")
            );
            (m, Some(posterior))
        }
    };
    let config = FitConfig {
        modes,
        model,
        restarts: args.restarts,
        seed: args.seed,
        ..FitConfig::default()
    };
    let result = fit(&features, &annotators, &config)?;
    out!(
        "{} session{} of `{}`, {} rankings, M = {}, {}: fitted in {:.2} s",
        files.len(),
        if files.len() == 1 { "" } else { "s" },
        set.name,
        result.rankings.iter().sum::<usize>(),
        modes,
        match config.model {
            PoolModel::PerAnnotator => "one mode per annotator",
            PoolModel::PerRanking => "each ranking its own mode",
        },
        started.elapsed().as_secs_f64()
    );
    let names = &set.feature_names;
    let with_rankings = result.rankings.iter().filter(|&&n| n > 0).count();
    if model == PoolModel::PerAnnotator && with_rankings < modes {
        // One mode per annotator: fewer annotators than modes leave modes empty.
        out!(
            "note: {with_rankings} session{} with rankings can fill at most {with_rankings} of \
             the M = {modes} modes when each annotator has one mode; --modes {} fits just those, \
             --model ranking lets each ranking draw its mode",
            if with_rankings == 1 { "" } else { "s" },
            with_rankings.max(1)
        );
    }
    for m in 0..result.params.modes() {
        // The sessions' share of this mode: none means its weights are only the prior's.
        let share: f64 = result.responsibilities.iter().map(|r| r[m]).sum();
        if share < 0.005 && result.params.alpha[m] < 0.005 {
            out!(
                "mode {}: α = {:.2}; empty, no session's rankings come from it",
                m + 1,
                result.params.alpha[m]
            );
            continue;
        }
        let omega = result.params.omega(m);
        let mut order: Vec<usize> = (0..omega.len()).collect();
        order.sort_by(|&a, &b| omega[b].abs().total_cmp(&omega[a].abs()));
        let strongest: Vec<String> = order
            .iter()
            .take(3)
            .map(|&f| format!("{:+.2} {}", omega[f], names[f]))
            .collect();
        out!(
            "mode {}: α = {:.2}; strongest weights {}",
            m + 1,
            result.params.alpha[m],
            strongest.join(", ")
        );
    }
    for ((path, _), (r, n)) in files
        .iter()
        .zip(result.responsibilities.iter().zip(&result.rankings))
    {
        let (m, p) = r
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(m, p)| (m, *p))
            .unwrap_or((0, 0.0));
        if *n == 0 {
            // Only skipped queries: the answers say nothing of this annotator's mode.
            out!("{}: no rankings, no mode", path.display());
        } else {
            out!(
                "{}: mode {} with p = {p:.2} ({})",
                path.display(),
                m + 1,
                mixrank::text::count(*n, "ranking")
            );
        }
    }
    if let Some(out) = &args.out {
        let doc = mixrank::session::pooled_model_json(
            &result,
            config.model,
            &files,
            names,
            modes_in_use.as_deref(),
        )?;
        let mut bytes = serde_json::to_vec_pretty(&doc)?;
        bytes.push(b'\n');
        write_atomic(out, &bytes)?;
        eprintln!("wrote {}", out.display());
    }
    Ok(())
}
