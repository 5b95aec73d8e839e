//! Pure helpers of the Profiler panel: the history chart's scale (a robust maximum of the
//! frames shown, so it follows the data both ways) and the plausibility check of GPU times
//! (lavapipe has reported tens of seconds for passes of millisecond frames).

use renderer::FrameSpan;
use renderer::graph::PassTiming;

/// A GPU time above this is never real for one frame of an interactive view.
pub const MAX_PLAUSIBLE_GPU_MS: f64 = 10_000.0;

/// Smallest top of the history chart (an empty or all-zero history).
const MIN_TOP_MS: f64 = 0.01;

/// Top of the history chart for these frame totals: 1.25 times their 95th percentile, so one
/// slow frame (the first, a resize) does not flatten the rest, and fast frames fill the chart
/// instead of hugging the floor of a fixed 16.6 ms scale.
pub fn history_top_ms(totals: &[f64]) -> f64 {
    let finite: Vec<f64> = totals.iter().copied().filter(|v| v.is_finite() && *v >= 0.0).collect();
    let p95 = crate::profile_trace::TimeStats::of(&finite).map_or(0.0, |s| s.p95_ms);
    (p95 * 1.25).max(MIN_TOP_MS)
}

/// Why a frame's GPU times cannot be real, if they cannot: a time that is negative or not a
/// number, above [`MAX_PLAUSIBLE_GPU_MS`], or longer than the wall time from the frame's start
/// to its results (`span`; the GPU work ran between the two).
pub fn implausible_gpu_time(frame: &[PassTiming], span: Option<&FrameSpan>) -> Option<String> {
    let wall_ms = span.map(FrameSpan::wall_ms);
    frame.iter().find_map(|t| {
        let gpu_ms = t.gpu_ms?;
        if !gpu_ms.is_finite() || gpu_ms < 0.0 {
            Some(format!("{}: {gpu_ms} ms", t.name))
        } else if gpu_ms > MAX_PLAUSIBLE_GPU_MS {
            Some(format!("{}: {:.1} s on the GPU", t.name, gpu_ms / 1e3))
        } else {
            wall_ms.filter(|wall| gpu_ms > *wall).map(|wall| {
                format!(
                    "{}: {gpu_ms:.3} ms on the GPU in a frame whose results came {wall:.3} ms after it began",
                    t.name
                )
            })
        }
    })
}

/// Wall time from the start of the frame before the newest to the start of the newest (the
/// frame interval, waits and UI included), when there are two.
pub fn frame_interval_ms(spans: &[FrameSpan]) -> Option<f64> {
    let [.., before, newest] = spans else { return None };
    Some(newest.started.saturating_duration_since(before.started).as_secs_f64() * 1e3)
}

#[cfg(test)]
mod tests {
    use std::time::{Duration, Instant};

    use super::*;

    fn timing(name: &'static str, gpu_ms: Option<f64>) -> PassTiming {
        PassTiming { name, cpu_ms: 0.01, gpu_ms }
    }

    #[test]
    fn the_scale_follows_the_data() {
        // Fast frames fill the chart instead of sitting under a fixed 16.6 ms scale.
        let fast = vec![0.2; 300];
        assert!((history_top_ms(&fast) - 0.25).abs() < 1e-9, "{}", history_top_ms(&fast));
        // One huge frame (a resize, a shader build) does not flatten the rest.
        let mut spiky = vec![2.0; 299];
        spiky.push(5_000.0);
        assert!((history_top_ms(&spiky) - 2.5).abs() < 1e-9);
        // Slow frames raise it.
        assert!((history_top_ms(&[40.0; 50]) - 50.0).abs() < 1e-9);
        // Nothing (or garbage) shown: a small positive top.
        assert!(history_top_ms(&[]) > 0.0);
        assert!(history_top_ms(&[f64::NAN, f64::INFINITY, 0.0]) > 0.0);
    }

    #[test]
    fn impossible_gpu_times_are_caught() {
        let start = Instant::now();
        let span = FrameSpan { started: start, results_at: start + Duration::from_millis(20) };
        let fine = [timing("gbuffer", Some(1.5)), timing("tonemap", None)];
        assert_eq!(implausible_gpu_time(&fine, Some(&span)), None);
        // Tens of seconds for a frame whose results came 20 ms after it began.
        let lavapipe = [timing("gbuffer", Some(1.5)), timing("lighting", Some(35_000.0))];
        let why = implausible_gpu_time(&lavapipe, Some(&span)).expect("implausible");
        assert!(why.contains("lighting"), "{why}");
        // Longer than the frame's own wall time, though under the absolute cap.
        assert!(implausible_gpu_time(&[timing("shadow_atlas", Some(500.0))], Some(&span)).is_some());
        // Without a span only the absolute checks apply.
        assert_eq!(implausible_gpu_time(&[timing("shadow_atlas", Some(500.0))], None), None);
        assert!(implausible_gpu_time(&[timing("cull", Some(20_000.0))], None).is_some());
        assert!(implausible_gpu_time(&[timing("cull", Some(-1.0))], None).is_some());
        assert!(implausible_gpu_time(&[timing("cull", Some(f64::NAN))], None).is_some());
    }

    #[test]
    fn the_frame_interval_is_between_the_two_newest_starts() {
        let t = Instant::now();
        let span = |ms: u64| FrameSpan {
            started: t + Duration::from_millis(ms),
            results_at: t + Duration::from_millis(ms + 5),
        };
        assert_eq!(frame_interval_ms(&[span(0)]), None);
        let interval = frame_interval_ms(&[span(0), span(10), span(110)]).expect("two frames");
        assert!((interval - 100.0).abs() < 1e-6, "{interval}");
    }
}
