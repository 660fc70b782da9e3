//! The contract between the processes of the car stack: fixed-size
//! `#[repr(C)]` messages exchanged through iceoryx2 shared memory, their
//! schema version, the service names and the per-run iceoryx2 configuration
//! (runtime.md).

pub mod clock;
pub mod error;
pub mod input;
pub mod key;
pub mod logging;
pub mod messages;
pub mod node;
pub mod run;
pub mod transport;
pub mod version;

pub use error::{SchemaError, TransportError};
pub use messages::*;
pub use run::{RunIdentity, Services};
pub use transport::{Endpoint, Receiver, Sender};
pub use version::SCHEMA_VERSION;
