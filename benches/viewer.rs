//! How long starting the Rerun viewer holds up the caller (the TUI's `o` key): a viewer that
//! exits at once is reported after the short start-up watch, a running one is left in the
//! background. Run with `cargo bench --bench viewer` (Unix: the viewers are shell scripts).

use std::path::{Path, PathBuf};

use criterion::{criterion_group, criterion_main, Criterion};
use mixrank::viz::{self, OpenOutcome};

fn script(dir: &Path, body: &str) -> PathBuf {
    use std::os::unix::fs::PermissionsExt;
    let p = dir.join(format!("rerun-{}", body.len()));
    std::fs::write(&p, format!("#!/bin/sh\n{body}\n")).unwrap();
    std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
    p
}

fn benches(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("x.rrd");
    std::fs::write(&file, b"").unwrap();
    let failing = script(dir.path(), "echo 'no display found' >&2; exit 1");
    let running = script(dir.path(), "sleep 5");
    let mut group = c.benchmark_group("open_in_viewer");
    group.sample_size(10);
    group.bench_function("viewer_exits_at_once", |b| {
        b.iter(|| viz::open_in_viewer_with(&failing, &file))
    });
    group.bench_function("viewer_keeps_running", |b| {
        b.iter(|| {
            if let OpenOutcome::Spawned { pid } = viz::open_in_viewer_with(&running, &file) {
                let _ = std::process::Command::new("kill")
                    .arg(pid.to_string())
                    .status();
            }
        })
    });
    group.finish();
}

criterion_group!(viewer, benches);
criterion_main!(viewer);
