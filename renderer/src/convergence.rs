//! Whether rendering the same view again still changes the image: the temporal ambient
//! occlusion averages up to [`crate::ao::MAX_ACCUMULATED_FRAMES`] frames, and occlusion culling
//! tests against the previous frame's depth. A window renders while this says so, then sleeps.

/// Frames after a change that still change the image of an unchanged view.
pub fn frames_to_settle(temporal_ao: bool, occlusion_culling: bool) -> u32 {
    if temporal_ao { crate::ao::MAX_ACCUMULATED_FRAMES } else { u32::from(occlusion_culling) }
}

/// Counts down the frames of an unchanged view until the accumulation has converged.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Convergence {
    frames_left: u32,
    /// What changed frames need (kept so a switch of settings that lowers it takes effect).
    settle: u32,
}

impl Convergence {
    /// Takes a rendered frame: `changed` when its view, size, settings or scene differ from the
    /// previous frame's; `settle` is [`frames_to_settle`] for its settings.
    pub fn frame_rendered(&mut self, changed: bool, settle: u32) {
        if changed || settle != self.settle {
            self.frames_left = settle;
        } else {
            self.frames_left = self.frames_left.saturating_sub(1);
        }
        self.settle = settle;
    }

    /// Whether another frame of the same view would still change the image.
    pub fn needs_more_frames(&self) -> bool {
        self.frames_left > 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn temporal_ao_settles_after_its_accumulation_window() {
        let settle = frames_to_settle(true, true);
        let mut c = Convergence::default();
        c.frame_rendered(true, settle);
        for _ in 0..settle - 1 {
            assert!(c.needs_more_frames());
            c.frame_rendered(false, settle);
        }
        assert!(c.needs_more_frames(), "one frame short of the window");
        c.frame_rendered(false, settle);
        assert!(!c.needs_more_frames(), "converged after {settle} unchanged frames");
        c.frame_rendered(true, settle);
        assert!(c.needs_more_frames(), "a change starts again");
    }

    #[test]
    fn without_temporal_effects_one_frame_is_enough() {
        let mut c = Convergence::default();
        c.frame_rendered(true, frames_to_settle(false, false));
        assert!(!c.needs_more_frames());
        c.frame_rendered(true, frames_to_settle(false, true));
        assert!(c.needs_more_frames(), "occlusion culling reads the previous depth once");
        c.frame_rendered(false, frames_to_settle(false, true));
        assert!(!c.needs_more_frames());
    }
}
