//! Signal processing for IDIM-LS (paper section III, after eq. 10): zero-phase low-pass
//! filtering, differentiation and parallel decimation, MATLAB-compatible by default
//! because the field compares its results with MATLAB's.
//!
//! Hand-written: the Rust crates measured here either lack Chebyshev designs (sci-rs panics
//! with `todo!()`), or reproduce neither MATLAB's `decimate` nor its edge handling.

mod blocks;
mod decimate;
mod design;
mod diff;
mod filtfilt;
mod lanes;
mod resample;
mod spectrum;
mod streaming;

pub use blocks::{Fill, Sink};
pub use decimate::{decimate, decimate_blocks, decimate_blocks_into, decimate_len, decimate_many, decimate_many_on, decimate_many_zeroed_on, decimation_filtfilt, DecimateOffset, SOS_ABOVE};
pub use design::{butter, butter_sos, cheby1, cheby1_sos, Biquad, TransferFunction};
pub use diff::{central_difference, central_difference_at};
pub use filtfilt::{filtfilt, filtfilt_many, filtfilt_many_kept, lfilter, lfilter_zi, sos_impulse_response, sosfiltfilt_many, sosfiltfilt_many_kept, Padding};
pub use lanes::{Keep, Zero};
pub use resample::{jitter, linear_at, spline_at, uniform_cubic_at, Jitter};
pub use spectrum::{position_spectrum, PositionSpectrum, NOISE_SHARE};
pub use streaming::{FrozenStream, StreamReader, StreamingFiltfilt};
