//! `wire`: everything that crosses Zenoh, and nothing that computes.
//!
//! The messages of a run (`msg`) and of the host daemons (`host`) and their one codec
//! (`codec`: bincode 2, a version byte, a size limit; `docs/wire.md` spells it out),
//! every key expression (`keys`), an external plant's tiny codec (`plant`), who may speak (`members`, and a listener's whole gate in `listener`), an agent's part of the
//! scenario (`slice`), the channel model as data (`link`) and the vocabulary they
//! share (`vocab`). An agent process, an observer or a test links this crate without
//! any numerics, scenario parsing or design code.

pub mod codec;
pub mod host;
pub mod keys;
pub mod link;
pub mod listener;
pub mod members;
pub mod msg;
pub mod plant;
pub mod slice;
pub mod vocab;

pub use codec::{encode, WireError, VERSION};
pub use host::{
    check_file_name, decode_host_event, decode_host_reply, decode_host_request, HostEvent,
    HostReply, HostRequest, RestartOrder, SpawnOrder,
};
pub use msg::{
    decode_control, decode_sample, decode_sample_any, decode_slice, decode_status, Control,
    FinalStatus, Mode, SampleMsg, SenderLatency, Status, LATENCY_KEEP,
};
pub use slice::{AgentSlice, Mat, SliceError, SliceNeighbour};
pub use vocab::{Adaptive, AdaptiveInit, Extras, Role, Scheme, SourceId, Spec, TriggerParams};
