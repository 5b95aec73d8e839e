//! Per-pass timing statistics and Chrome trace export (Perfetto, chrome://tracing) of frames
//! of `Renderer::pass_timings()`: pure functions shared by the profiler panel and
//! `editor profile`.

use renderer::graph::PassTiming;
use serde_json::{Value, json};

/// Process id of every event; thread 1 is the CPU lane, thread 2 the GPU lane.
pub const PID: u32 = 1;
pub const CPU_TID: u32 = 1;
pub const GPU_TID: u32 = 2;

/// Mean, min, max and 95th percentile of a set of times in milliseconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TimeStats {
    pub mean_ms: f64,
    pub min_ms: f64,
    pub max_ms: f64,
    pub p95_ms: f64,
    pub samples: usize,
}

impl TimeStats {
    /// Statistics of `values`; `None` when there are none.
    pub fn of(values: &[f64]) -> Option<Self> {
        if values.is_empty() {
            return None;
        }
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        // Nearest-rank percentile.
        let rank = ((0.95 * n as f64).ceil() as usize).clamp(1, n);
        Some(Self {
            mean_ms: sorted.iter().sum::<f64>() / n as f64,
            min_ms: sorted[0],
            max_ms: sorted[n - 1],
            p95_ms: sorted[rank - 1],
            samples: n,
        })
    }
}

/// Statistics of one pass over many frames.
#[derive(Clone, Debug, PartialEq)]
pub struct PassSummary {
    pub name: &'static str,
    pub cpu: Option<TimeStats>,
    pub gpu: Option<TimeStats>,
}

/// Pass names in the order they first appear in `frames`.
pub fn pass_names(frames: &[Vec<PassTiming>]) -> Vec<&'static str> {
    let mut names = Vec::new();
    for frame in frames {
        for t in frame {
            if !names.contains(&t.name) {
                names.push(t.name);
            }
        }
    }
    names
}

/// Per-pass CPU and GPU statistics over `frames`, in pass order.
pub fn summarize(frames: &[Vec<PassTiming>]) -> Vec<PassSummary> {
    pass_names(frames)
        .into_iter()
        .map(|name| {
            let of_pass = || frames.iter().flatten().filter(move |t| t.name == name);
            let cpu: Vec<f64> = of_pass().map(|t| t.cpu_ms).collect();
            let gpu: Vec<f64> = of_pass().filter_map(|t| t.gpu_ms).collect();
            PassSummary { name, cpu: TimeStats::of(&cpu), gpu: TimeStats::of(&gpu) }
        })
        .collect()
}

/// Sum of a frame's CPU pass times.
pub fn frame_cpu_ms(frame: &[PassTiming]) -> f64 {
    frame.iter().map(|t| t.cpu_ms).sum()
}

/// Sum of a frame's GPU pass times; `None` when no pass has one.
pub fn frame_gpu_ms(frame: &[PassTiming]) -> Option<f64> {
    let times: Vec<f64> = frame.iter().filter_map(|t| t.gpu_ms).collect();
    (!times.is_empty()).then(|| times.iter().sum())
}

fn complete_event(name: &str, ts_us: f64, dur_us: f64, tid: u32, args: Value) -> Value {
    json!({ "name": name, "cat": "pass", "ph": "X", "ts": ts_us, "dur": dur_us, "pid": PID, "tid": tid, "args": args })
}

fn metadata_event(name: &str, tid: Option<u32>, value: &str) -> Value {
    match tid {
        Some(tid) => json!({ "name": name, "ph": "M", "pid": PID, "tid": tid, "args": { "name": value } }),
        None => json!({ "name": name, "ph": "M", "pid": PID, "args": { "name": value } }),
    }
}

/// A Chrome trace of `frames`: per frame, one complete event per pass on the CPU lane
/// (passes back to back from the frame start) and, where measured, one on the GPU lane
/// (durations in order from the same start). Frames follow each other on the time axis.
pub fn chrome_trace(frames: &[Vec<PassTiming>]) -> Value {
    let mut events = vec![
        metadata_event("process_name", None, "renderer"),
        metadata_event("thread_name", Some(CPU_TID), "CPU"),
        metadata_event("thread_name", Some(GPU_TID), "GPU"),
    ];
    let mut frame_start_us = 0.0;
    for (index, frame) in frames.iter().enumerate() {
        let mut cpu_us = frame_start_us;
        let mut gpu_us = frame_start_us;
        for t in frame {
            let dur = t.cpu_ms.max(0.0) * 1e3;
            let args = json!({ "frame": index, "cpu_ms": t.cpu_ms });
            events.push(complete_event(t.name, cpu_us, dur, CPU_TID, args));
            cpu_us += dur;
            if let Some(gpu_ms) = t.gpu_ms {
                let dur = gpu_ms.max(0.0) * 1e3;
                let args = json!({ "frame": index, "gpu_ms": gpu_ms });
                events.push(complete_event(t.name, gpu_us, dur, GPU_TID, args));
                gpu_us += dur;
            }
        }
        // A small gap keeps frames apart in the viewer.
        frame_start_us = cpu_us.max(gpu_us) + 10.0;
    }
    json!({ "traceEvents": events, "displayTimeUnit": "ms" })
}

/// Writes the Chrome trace of `frames` to `path` (creating its folder).
pub fn write_chrome_trace(path: &std::path::Path, frames: &[Vec<PassTiming>]) -> anyhow::Result<()> {
    use anyhow::Context;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let text = serde_json::to_string(&chrome_trace(frames))?;
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

/// One line: mean CPU / GPU milliseconds per pass (`-` where no GPU time was measured).
pub fn summary_line(frames: &[Vec<PassTiming>]) -> String {
    let parts: Vec<String> = summarize(frames)
        .iter()
        .map(|s| {
            let cpu = s.cpu.map_or_else(|| "-".to_owned(), |c| format!("{:.3}", c.mean_ms));
            let gpu = s.gpu.map_or_else(|| "-".to_owned(), |g| format!("{:.3}", g.mean_ms));
            format!("{} {cpu}/{gpu}", s.name)
        })
        .collect();
    format!("{} frames, mean CPU/GPU ms per pass: {}", frames.len(), parts.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn timing(name: &'static str, cpu_ms: f64, gpu_ms: Option<f64>) -> PassTiming {
        PassTiming { name, cpu_ms, gpu_ms }
    }

    #[test]
    fn stats_have_nearest_rank_p95() {
        let values: Vec<f64> = (1..=100).map(f64::from).collect();
        let s = TimeStats::of(&values).expect("stats");
        assert_eq!((s.min_ms, s.max_ms, s.p95_ms, s.samples), (1.0, 100.0, 95.0, 100));
        assert!((s.mean_ms - 50.5).abs() < 1e-9);
        assert!(TimeStats::of(&[]).is_none());
    }

    #[test]
    fn trace_has_one_event_per_pass_per_lane_with_data() {
        let frames = vec![
            vec![timing("cull", 0.5, Some(0.2)), timing("gbuffer", 1.0, Some(2.0))],
            vec![timing("cull", 0.4, None), timing("gbuffer", 1.1, Some(2.1))],
        ];
        let trace = chrome_trace(&frames);
        let events = trace["traceEvents"].as_array().expect("events");
        let complete: Vec<&Value> = events.iter().filter(|e| e["ph"] == "X").collect();
        assert_eq!(complete.len(), 7);
        assert_eq!(complete.iter().filter(|e| e["tid"] == GPU_TID).count(), 3);
        // CPU bars are laid out back to back: gbuffer starts where cull ends.
        let cpu: Vec<&&Value> = complete.iter().filter(|e| e["tid"] == CPU_TID).collect();
        assert_eq!(cpu[1]["ts"].as_f64(), Some(500.0));
        assert_eq!(trace["displayTimeUnit"], "ms");
        assert!(summary_line(&frames).contains("cull 0.450/0.200"));
    }
}
