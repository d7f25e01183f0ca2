//! Exports of a render job to other renderers' scene formats, for cross-checking.

pub mod mitsuba;
