//! The GPU backend through the binary: a short flight end to end on the software adapter, `bench`
//! on both backends, and the backend choice without an adapter (WGPU_BACKEND=gl leaves wgpu no
//! primary backend, which is what a machine without a Vulkan driver looks like).
//!
//! Without an adapter the GPU runs print a notice and pass, except under CI (the `CI` environment
//! variable), where a missing adapter fails them.

mod binary;
mod common;

use std::process::Command;

use binary::{repo, stderr, stdout, tmp};
use serde_json::Value;

fn wingfarm_env(args: &[&str], env: &[(&str, &str)]) -> std::process::Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_wingfarm"));
    c.args(args).current_dir(repo());
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run wingfarm")
}

/// `wingfarm bench` of the sparrow cruise on `backend` with these populations.
fn bench_sparrow(
    backend: &str,
    populations: &str,
    extra: &[&str],
    env: &[(&str, &str)],
) -> std::process::Output {
    let mut args = vec![
        "bench",
        "--backend",
        backend,
        "--scene",
        "scenes/flights/sparrow_cruise.toml",
        "--population",
        populations,
    ];
    args.extend_from_slice(extra);
    wingfarm_env(&args, env)
}

/// One wingbeat of the sparrow cruise optimized on the GPU backend and verified by the f64
/// reference: the outputs are written and the verification's gap is recorded.
#[test]
fn a_short_flight_flies_on_the_gpu_backend() {
    if !common::gpu::have_adapter() {
        return;
    }
    let dir = tmp("gpu-fly");
    let _ = std::fs::remove_dir_all(&dir);
    let d = dir.to_str().unwrap();
    let o = wingfarm_env(
        &[
            "fly",
            "scenes/flights/sparrow_cruise.toml",
            "--out",
            d,
            "--backend",
            "gpu",
            "--population",
            "16",
            "--budget",
            "32",
            "--max-wingbeats",
            "1",
        ],
        &[],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "wingbeats.json",
        "flight.csv",
        "flight.glb",
        "trajectory.png",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing; stderr: {}", stderr(&o));
    }
    let w: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("wingbeats.json")).unwrap())
            .unwrap();
    let text = w.to_string();
    assert!(text.contains("gpu"), "backend not recorded: {text}");
    let beats = w["wingbeats"].as_array().expect("wingbeats array");
    assert_eq!(beats.len(), 1);
    assert!(
        text.contains("gap"),
        "the f32-vs-f64 gap is not recorded: {text}"
    );
}

/// `bench` prints one row per population with positive throughput, on the CPU and the GPU.
#[test]
fn bench_reports_throughput_per_population() {
    let mut backends = vec!["cpu"];
    if common::gpu::have_adapter() {
        backends.push("gpu");
    }
    for backend in backends {
        let o = bench_sparrow(backend, "1,3", &["--json"], &[]);
        assert!(o.status.success(), "{backend}: {}", stderr(&o));
        let r: Value = serde_json::from_str(&stdout(&o)).unwrap();
        let rows = r["rows"].as_array().unwrap();
        assert_eq!(rows.len(), 2, "{backend}");
        for (row, n) in rows.iter().zip([1, 3]) {
            assert_eq!(row["population"], n);
            assert!(row["bird_steps_per_second"].as_f64().unwrap() > 0.0);
            assert!(row["bird_steps"].as_u64().unwrap() >= n as u64);
        }
        assert!(r["backend"].as_str().unwrap().starts_with(backend));
        // The GPU kernel is the adapter's own: CI's software adapter runs one candidate per
        // invocation.
        let kernel = if backend == "gpu" {
            Value::from("invocations")
        } else {
            Value::Null
        };
        assert_eq!(r["kernel"], kernel, "{backend}");
        // CI's software adapter is Vulkan (lavapipe): the sparrow's kernel is proven not to need
        // naga's run-time checks and built without them (src/farm/gpu/checks.rs).
        if backend == "gpu" && r["backend"].as_str().unwrap().contains("Vulkan") {
            assert_eq!(r["build"]["checks_proven"], Value::Bool(true), "{r}");
        }
    }
}

/// `--kernel` on the CPU backend is refused (exit 2), and a `WINGFARM_KERNEL` that names no kernel
/// or a `WINGFARM_SHADER_CHECKS` that names no setting is a clear error before any kernel is built.
#[test]
fn a_kernel_choice_the_backend_cannot_honour_is_refused() {
    let o = bench_sparrow("cpu", "1", &["--kernel", "lanes"], &[]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--kernel: the CPU backend has no GPU kernel"),
        "{}",
        stderr(&o)
    );
    if !common::gpu::have_adapter() {
        return;
    }
    let o = bench_sparrow("gpu", "1", &[], &[("WINGFARM_KERNEL", "sideways")]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("WINGFARM_KERNEL=sideways: expected invocations or lanes"),
        "{}",
        stderr(&o)
    );
    let o = bench_sparrow("gpu", "1", &[], &[("WINGFARM_SHADER_CHECKS", "off")]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("WINGFARM_SHADER_CHECKS=off: expected on or proven"),
        "{}",
        stderr(&o)
    );
}

/// Without an adapter, `--backend gpu` is a clear error (exit 1) and `auto` falls back to the CPU
/// with a one-line notice.
#[test]
fn without_an_adapter_gpu_fails_and_auto_falls_back() {
    let no_gpu = [("WGPU_BACKEND", "gl")];
    let o = bench_sparrow("gpu", "1", &[], &no_gpu);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--backend gpu: no wgpu adapter found"),
        "{}",
        stderr(&o)
    );
    let o = bench_sparrow("auto", "1", &[], &no_gpu);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("notice: no GPU adapter found: scoring on the CPU"),
        "{}",
        stderr(&o)
    );
    assert!(stdout(&o).contains("backend cpu"), "{}", stdout(&o));
}
