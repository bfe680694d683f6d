//! What every solve of a continuation shares: the model, the settings, the cancel flag and the
//! observer.
use std::sync::atomic::{AtomicBool, Ordering};

use crate::bvp;
use crate::model::Model;

use super::report::StepReport;
use super::settings::Settings;

/// What every solve of a continuation needs: the model, the settings of the continuation and
/// of its BVP solves, the cancel flag (polled between solves and inside Newton) and the
/// observer (called after every BVP solve).
pub struct Context<'a> {
    /// The UAV problem.
    pub model: &'a Model,
    /// The continuation's settings.
    pub settings: &'a Settings,
    /// The settings of every BVP solve.
    pub bvp: &'a bvp::Settings,
    /// Raised to stop.
    pub cancel: &'a AtomicBool,
    /// Told about every BVP solve.
    pub observer: &'a mut dyn FnMut(&StepReport),
}

impl Context<'_> {
    /// The same context, borrowed for a shorter while (to pass it on and use it again).
    pub fn reborrow(&mut self) -> Context<'_> {
        Context {
            model: self.model,
            settings: self.settings,
            bvp: self.bvp,
            cancel: self.cancel,
            observer: &mut *self.observer,
        }
    }

    /// The same context on another model (e.g. a subset of the obstacles).
    pub fn with_model<'b>(&'b mut self, model: &'b Model) -> Context<'b> {
        Context {
            model,
            ..self.reborrow()
        }
    }

    /// The same context with other BVP settings (e.g. a smaller budget).
    pub fn with_bvp<'b>(&'b mut self, bvp: &'b bvp::Settings) -> Context<'b> {
        Context {
            bvp,
            ..self.reborrow()
        }
    }

    /// Whether the cancel flag is raised.
    pub fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}
