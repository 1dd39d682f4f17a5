//! The Xsens MVN network stream on the host: the live [`receiver`] (a named
//! thread that keeps the newest complete sample in a lock-free [`handoff`](mod@handoff)
//! for the real-time thread) and the stand-in [`streamer`] that sends a
//! recording exactly like a live suit.
pub mod handoff;
pub mod json;
pub mod receiver;
pub mod streamer;

pub use handoff::{HandoffReader, HandoffWriter, handoff};
pub use receiver::{LiveSample, Receiver, ReceiverConfig, ReceiverStats};
pub use streamer::{ReplayOptions, ReplayReport, replay, sample_datagrams};
