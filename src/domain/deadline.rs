//! The one deadline of a domain's queries: the run's time limit and, optionally, the end of
//! the current slice of work.
//!
//! Initialization is one call of the mesher that asks the domain tens of thousands of
//! questions. So that a time limit stops a slow oracle there (a label function, a JavaScript
//! callback), the mesher installs a [`Deadline`] around it ([`Deadline::install`], natively
//! and in WebAssembly alike) and the oracles check it ([`Deadline::check`]): past its time
//! they fail with [`DomainErrorKind::DeadlinePassed`](super::DomainErrorKind), which the
//! mesher turns into its time-limit stop. With an end of slice (set by a caller that must
//! return to an event loop, the wasm binding), callbacks that remember their answers fail with
//! [`DomainErrorKind::SliceEnded`](super::DomainErrorKind) once the slice's time is up (after
//! at least one call in it): the step returns and the next one starts initialization again,
//! answered from memory up to where it stopped.
//!
//! The deadline lives in a thread-local (the oracle trait's queries have no room for it and
//! wasm32 has one thread); it is installed only for the duration of a scope.

use super::DomainError;
use std::cell::Cell;

/// A point in time (seconds of [`crate::sys::now_seconds`]) by which a domain's queries must
/// stop, and optionally an earlier end of slice. Infinity means none.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Deadline {
    /// The time limit: queries fail with `DeadlinePassed` after it.
    pub at: f64,
    /// The end of this slice of work: remembering queries fail with `SliceEnded` after it.
    pub slice_end: f64,
}

/// The installed deadline, the evaluations since the clock was last read (sampled checks),
/// and the calls in the current slice.
struct Current {
    deadline: Deadline,
    sampled: u32,
    slice_calls: u64,
}

thread_local! {
    static CURRENT: Cell<Current> = const {
        Cell::new(Current { deadline: Deadline::NONE, sampled: 0, slice_calls: 0 })
    };
}

/// How often [`Deadline::check_sampled`] reads the clock (every this many evaluations).
const SAMPLE: u32 = 64;

impl Deadline {
    /// No deadline, no slice.
    pub const NONE: Deadline = Deadline { at: f64::INFINITY, slice_end: f64::INFINITY };

    /// A deadline `seconds_left` from now (none when `None`), with a slice of `slice`
    /// seconds from now (none when `None`).
    pub fn from_now(seconds_left: Option<f64>, slice: Option<f64>) -> Deadline {
        let now = crate::sys::now_seconds();
        Deadline {
            at: seconds_left.map_or(f64::INFINITY, |t| now + t.max(0.0)),
            slice_end: slice.map_or(f64::INFINITY, |s| now + s),
        }
    }

    /// Is there an end of slice? (Callback domains remember their answers while there is.)
    pub fn has_slice(&self) -> bool {
        self.slice_end.is_finite()
    }

    /// The deadline installed on this thread ([`Deadline::NONE`] outside a scope).
    pub fn current() -> Deadline {
        CURRENT.with(|c| {
            let cur = c.replace(Current { deadline: Deadline::NONE, sampled: 0, slice_calls: 0 });
            let d = cur.deadline;
            c.set(cur);
            d
        })
    }

    /// Installs this deadline on this thread until the returned scope is dropped (the
    /// previous one is then restored).
    pub fn install(self) -> DeadlineScope {
        let previous = CURRENT.with(|c| c.replace(Current { deadline: self, sampled: 0, slice_calls: 0 }).deadline);
        DeadlineScope { previous }
    }

    /// For costly queries (callbacks), at every call: fails once the time limit has passed
    /// (`what` names the oracle in the message) or, after at least one call in the slice,
    /// once the slice has ended.
    ///
    /// # Errors
    /// [`DomainError::deadline_passed`] or [`DomainError::slice_ended`].
    #[inline]
    pub fn check(what: &str) -> Result<(), DomainError> {
        CURRENT.with(|c| {
            let mut cur = c.replace(Current { deadline: Deadline::NONE, sampled: 0, slice_calls: 0 });
            let r = cur.check_now(what, true);
            if r.is_ok() && (cur.deadline.at.is_finite() || cur.deadline.has_slice()) {
                cur.slice_calls += 1;
            }
            c.set(cur);
            r
        })
    }

    /// As [`Deadline::check`] for the time limit alone (queries whose answers are not
    /// remembered, which an end of slice would make start over).
    ///
    /// # Errors
    /// [`DomainError::deadline_passed`].
    #[inline]
    pub fn check_time_limit(what: &str) -> Result<(), DomainError> {
        let d = Deadline::current();
        if d.at.is_finite() && crate::sys::now_seconds() > d.at {
            return Err(DomainError::deadline_passed(what));
        }
        Ok(())
    }

    /// For cheap queries (a label function): the time limit alone, the clock read every
    /// [`SAMPLE`] evaluations.
    ///
    /// # Errors
    /// [`DomainError::deadline_passed`].
    #[inline]
    pub fn check_sampled(what: &str) -> Result<(), DomainError> {
        CURRENT.with(|c| {
            let mut cur = c.replace(Current { deadline: Deadline::NONE, sampled: 0, slice_calls: 0 });
            let mut r = Ok(());
            if cur.deadline.at.is_finite() {
                if cur.sampled < SAMPLE {
                    cur.sampled += 1;
                } else {
                    cur.sampled = 0;
                    if crate::sys::now_seconds() > cur.deadline.at {
                        r = Err(DomainError::deadline_passed(what));
                    }
                }
            }
            c.set(cur);
            r
        })
    }
}

impl Current {
    fn check_now(&self, what: &str, slices: bool) -> Result<(), DomainError> {
        let d = self.deadline;
        if d.at.is_finite() || d.has_slice() {
            let now = crate::sys::now_seconds();
            if now > d.at {
                return Err(DomainError::deadline_passed(what));
            }
            if slices && now > d.slice_end && self.slice_calls > 0 {
                return Err(DomainError::slice_ended(what));
            }
        }
        Ok(())
    }
}

/// Keeps a [`Deadline`] installed; restores the previous one when dropped.
#[must_use = "the deadline is removed when the scope is dropped"]
pub struct DeadlineScope {
    previous: Deadline,
}

impl Drop for DeadlineScope {
    fn drop(&mut self) {
        CURRENT.with(|c| c.set(Current { deadline: self.previous, sampled: 0, slice_calls: 0 }));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::domain::DomainErrorKind;

    #[test]
    fn passed_deadline_and_slice() {
        assert!(Deadline::check("x").is_ok());
        {
            let _s = Deadline { at: 0.0, slice_end: f64::INFINITY }.install();
            assert_eq!(Deadline::check("x").unwrap_err().kind, DomainErrorKind::DeadlinePassed);
            assert_eq!(Deadline::check_time_limit("x").unwrap_err().kind, DomainErrorKind::DeadlinePassed);
            // Sampled: the clock is read every SAMPLE evaluations.
            let fails = (0..=SAMPLE).filter(|_| Deadline::check_sampled("x").is_err()).count();
            assert_eq!(fails, 1);
        }
        assert_eq!(Deadline::current(), Deadline::NONE);
        let _s = Deadline { at: f64::INFINITY, slice_end: 0.0 }.install();
        // The first call of a slice always runs; the next one sees the slice's end.
        assert!(Deadline::check("x").is_ok());
        assert_eq!(Deadline::check("x").unwrap_err().kind, DomainErrorKind::SliceEnded);
        assert!(Deadline::check_time_limit("x").is_ok());
    }
}
