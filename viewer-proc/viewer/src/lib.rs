//! What the teach window shows and how a person's keys become a wheel
//! (docs/teach.md). Everything here is pure: the window and the bus are the
//! `viewer-proc` binary's; this library draws a [`Screen`] into an RGB
//! canvas and turns key presses into [`Controls`], so both are tested
//! without a display.

pub mod controls;
pub mod layout;
pub mod map_panel;
pub mod screen;
pub mod strip;
pub mod wheel;

pub use controls::{Action, Controls, Driver, Key};
pub use layout::Layout;
pub use screen::{FrameView, Screen};
pub use wheel::SteeringWheel;
