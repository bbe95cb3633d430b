//! Signal processing for IDIM-LS (paper section III, after eq. 10): zero-phase low-pass
//! filtering, differentiation and parallel decimation, MATLAB-compatible by default
//! because the field compares its results with MATLAB's.
//!
//! Hand-written: the Rust crates measured here either lack Chebyshev designs (sci-rs panics
//! with `todo!()`), or reproduce neither MATLAB's `decimate` nor its edge handling.

mod decimate;
mod design;
mod diff;
mod filtfilt;
mod streaming;

pub use decimate::{decimate, decimate_len, decimate_many, DecimateOffset};
pub use design::{butter, butter_sos, cheby1, Biquad, TransferFunction};
pub use diff::central_difference;
pub use filtfilt::{filtfilt, filtfilt_many, lfilter, lfilter_zi, Padding};
pub use streaming::StreamingFiltfilt;
