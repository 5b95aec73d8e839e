//! When the window draws, when the viewport renders and when the loop only polls the GPU:
//! pure decisions from what changed (input, a journal entry, a hot reload, a pick, temporal
//! accumulation still converging, a live profiler, egui's own repaint requests) and what the
//! GPU is still doing, so an idle editor renders nothing and sleeps until the next event, and
//! the UI thread never waits for the GPU.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// How often the loop polls the GPU while work or results are in flight (a poll never blocks).
pub const POLL_EVERY: Duration = Duration::from_millis(8);

/// What the viewport needs, gathered before each window frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ViewportNeeds {
    /// Camera, size, world (a journal entry), hidden groups, render settings, grid or shaders
    /// (a hot reload) differ from the last rendered frame.
    pub changed: bool,
    /// A click waits for a frame carrying its GPU pick.
    pub pick_pending: bool,
    /// Temporal effects have not converged (`Renderer::needs_more_frames`).
    pub accumulating: bool,
    /// The profiler panel is shown and live.
    pub live_profiler: bool,
    /// The previous viewport frame is still executing on the GPU.
    pub gpu_busy: bool,
}

impl ViewportNeeds {
    /// Whether the viewport wants a frame, now or once the GPU is free.
    pub fn wants_frame(self) -> bool {
        self.changed || self.pick_pending || self.accumulating || self.live_profiler
    }

    /// Whether to render the viewport in this window frame: it wants one and the GPU has
    /// finished the previous one (at most one viewport frame is in flight; the panel shows the
    /// last finished frame meanwhile).
    pub fn render_now(self) -> bool {
        self.wants_frame() && !self.gpu_busy
    }
}

/// Whether a window event asks for a redraw: egui said it needs one, unless the event is the
/// redraw itself (egui-winit answers `repaint: true` to `RedrawRequested`; asking again from it
/// redraws forever, which kept an idle editor at a full core).
pub fn event_requests_redraw(event: &winit::event::WindowEvent, egui_repaint: bool) -> bool {
    egui_repaint && !matches!(event, winit::event::WindowEvent::RedrawRequested)
}

/// What the loop knows when it is about to wait.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LoopState {
    pub now: Instant,
    /// When egui asked to be drawn again (an animation, a toast, a progress window, a tooltip).
    pub egui_repaint_at: Option<Instant>,
    /// The viewport wants another frame (see [`ViewportNeeds::wants_frame`]).
    pub viewport_wants_frame: bool,
    /// A window paint now would wait for submitted work (window work, or viewport work on a
    /// shared queue): it is skipped.
    pub paint_waits: bool,
    /// The last viewport frame (with its copy to the window's device) has not been shown.
    pub viewport_busy: bool,
    /// A finished viewport frame has reached the window's device and waits to be shown.
    pub frame_ready: bool,
    /// Results of finished frames (culling stats, GPU times, a pick) are still on their way.
    pub results_pending: bool,
    /// When unsaved changes go to the recovery file.
    pub autosave_at: Option<Instant>,
}

/// What the loop does next.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wake {
    /// Nothing to do until the next event.
    Sleep,
    /// Draw the window at this time.
    RedrawAt(Instant),
    /// Poll the GPU (without drawing) at this time.
    PollAt(Instant),
}

/// The next thing the loop does: draw at the earliest time something asked for, else poll the
/// GPU while work or results are in flight, else sleep. A viewport that wants a frame while
/// the GPU is busy polls until it is free rather than drawing (which would wait), and egui's
/// requests are paced to the poll meanwhile.
pub fn next_wake(s: &LoopState) -> Wake {
    let earliest = |a: Option<Instant>, b: Instant| Some(a.map_or(b, |a| a.min(b)));
    let mut redraw = s.egui_repaint_at;
    if (s.viewport_wants_frame && !s.viewport_busy && !s.paint_waits) || s.frame_ready {
        redraw = earliest(redraw, s.now);
    }
    if let Some(at) = s.autosave_at {
        redraw = earliest(redraw, at);
    }
    if s.paint_waits {
        // Its paint would be skipped: one UI frame (input, timers) per poll at most.
        redraw = redraw.map(|r| r.max(s.now + POLL_EVERY));
    }
    let poll = (s.paint_waits || s.viewport_busy || s.results_pending).then(|| s.now + POLL_EVERY);
    match (redraw, poll) {
        (Some(r), Some(p)) if p < r => Wake::PollAt(p),
        (Some(r), _) => Wake::RedrawAt(r),
        (None, Some(p)) => Wake::PollAt(p),
        (None, None) => Wake::Sleep,
    }
}

/// Counts submissions to the GPU queue and how many of them have finished (wgpu runs the
/// completion callbacks from non-blocking polls), so the loop can tell whether the GPU is busy
/// without waiting for it.
#[derive(Debug, Default)]
pub struct SubmittedWork {
    submitted: u64,
    done: Arc<AtomicU64>,
}

impl SubmittedWork {
    /// Call right after a `queue.submit`: its completion is counted when it finishes.
    pub fn submitted(&mut self, queue: &wgpu::Queue) {
        self.submitted += 1;
        let done = self.done.clone();
        queue.on_submitted_work_done(move || {
            done.fetch_add(1, Ordering::Release);
        });
    }

    /// Submissions not finished yet (as of the last poll).
    pub fn in_flight(&self) -> u64 {
        self.submitted.saturating_sub(self.done.load(Ordering::Acquire))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn idle(now: Instant) -> LoopState {
        LoopState {
            now,
            egui_repaint_at: None,
            viewport_wants_frame: false,
            paint_waits: false,
            viewport_busy: false,
            frame_ready: false,
            results_pending: false,
            autosave_at: None,
        }
    }

    #[test]
    fn a_redraw_does_not_ask_for_the_next_one() {
        use winit::event::WindowEvent;
        assert!(!event_requests_redraw(&WindowEvent::RedrawRequested, true), "egui says repaint to every redraw");
        assert!(event_requests_redraw(&WindowEvent::Focused(true), true), "input egui wants drawn");
        let resized = WindowEvent::Resized(winit::dpi::PhysicalSize::new(800, 600));
        assert!(event_requests_redraw(&resized, true));
        assert!(!event_requests_redraw(&WindowEvent::Focused(false), false), "egui did not ask");
    }

    #[test]
    fn an_idle_editor_sleeps() {
        let now = Instant::now();
        assert_eq!(next_wake(&idle(now)), Wake::Sleep);
        let settled = ViewportNeeds::default();
        assert!(!settled.render_now() && !settled.wants_frame(), "nothing changed, accumulation done");
    }

    #[test]
    fn every_reason_to_render_renders() {
        for needs in [
            ViewportNeeds { changed: true, ..Default::default() },
            ViewportNeeds { pick_pending: true, ..Default::default() },
            ViewportNeeds { accumulating: true, ..Default::default() },
            ViewportNeeds { live_profiler: true, ..Default::default() },
        ] {
            assert!(needs.render_now(), "{needs:?}");
            assert!(!ViewportNeeds { gpu_busy: true, ..needs }.render_now(), "waits for the GPU: {needs:?}");
            assert!(ViewportNeeds { gpu_busy: true, ..needs }.wants_frame());
        }
    }

    #[test]
    fn accumulation_draws_again_now_and_stops_once_converged() {
        let now = Instant::now();
        let converging = LoopState { viewport_wants_frame: true, ..idle(now) };
        assert_eq!(next_wake(&converging), Wake::RedrawAt(now));
        // Converged, the last frame's stats on their way: poll, don't draw.
        let reading = LoopState { results_pending: true, ..idle(now) };
        assert_eq!(next_wake(&reading), Wake::PollAt(now + POLL_EVERY));
        assert_eq!(next_wake(&idle(now)), Wake::Sleep);
    }

    #[test]
    fn a_busy_gpu_is_polled_not_waited_for() {
        let now = Instant::now();
        let busy = LoopState { viewport_wants_frame: true, paint_waits: true, viewport_busy: true, ..idle(now) };
        assert_eq!(next_wake(&busy), Wake::PollAt(now + POLL_EVERY));
        // egui's own repaints (animations, timers) still run while the GPU is busy, paced by
        // the poll rather than spinning.
        let animating = LoopState { egui_repaint_at: Some(now), ..busy };
        assert_eq!(next_wake(&animating), Wake::RedrawAt(now + POLL_EVERY));
    }

    #[test]
    fn a_slow_viewport_frame_on_its_own_device_does_not_hold_back_the_window() {
        let now = Instant::now();
        // The window has a device of its own: its paints do not wait for the viewport.
        let rendering = LoopState { viewport_busy: true, egui_repaint_at: Some(now), ..idle(now) };
        assert_eq!(next_wake(&rendering), Wake::RedrawAt(now), "panels draw at once");
        let input = LoopState { viewport_wants_frame: true, ..rendering };
        assert_eq!(next_wake(&input), Wake::RedrawAt(now), "and the viewport's next frame waits its turn");
        // Nothing to draw: polled, so the frame and its copy to the window arrive.
        assert_eq!(next_wake(&LoopState { viewport_busy: true, ..idle(now) }), Wake::PollAt(now + POLL_EVERY));
        // The copy arrived with nothing else asking for a paint: draw it now, never sleep on it.
        let arrived = LoopState { viewport_busy: true, frame_ready: true, ..idle(now) };
        assert_eq!(next_wake(&arrived), Wake::RedrawAt(now));
    }

    #[test]
    fn timers_wake_at_their_time() {
        let now = Instant::now();
        let toast = now + Duration::from_millis(500);
        assert_eq!(next_wake(&LoopState { egui_repaint_at: Some(toast), ..idle(now) }), Wake::RedrawAt(toast));
        let autosave = now + Duration::from_secs(60);
        let both = LoopState { egui_repaint_at: Some(toast), autosave_at: Some(autosave), ..idle(now) };
        assert_eq!(next_wake(&both), Wake::RedrawAt(toast));
        assert_eq!(next_wake(&LoopState { autosave_at: Some(autosave), ..idle(now) }), Wake::RedrawAt(autosave));
    }

    #[test]
    fn submitted_work_is_in_flight_until_a_poll_sees_it_done() {
        let Some(renderer) = renderer::headless::test_renderer(false) else { return };
        let (device, queue) = (&renderer.gpu.device, &renderer.gpu.queue);
        let mut work = SubmittedWork::default();
        assert_eq!(work.in_flight(), 0);
        let encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("test") });
        queue.submit([encoder.finish()]);
        work.submitted(queue);
        assert_eq!(work.in_flight(), 1, "counted until a poll runs its callback");
        // The viewport keeps showing its last finished frame meanwhile: no new frame starts.
        let needs = ViewportNeeds { changed: true, gpu_busy: work.in_flight() > 0, ..Default::default() };
        assert!(!needs.render_now() && needs.wants_frame());
        let _ = device.poll(wgpu::PollType::wait_indefinitely());
        assert_eq!(work.in_flight(), 0);
        assert!(ViewportNeeds { gpu_busy: work.in_flight() > 0, ..needs }.render_now());
    }
}
