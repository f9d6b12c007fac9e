//! The one integration-test binary of the `live` crate: live flights
//! through an in-process transport ([`in_process`]), no sockets: the
//! pipeline from the transport's samples to the log, the estimate
//! published back and a later replay of the log, as the DDS loopback tests
//! of the binary (`tests/it/live_dds*.rs`) check it over the network.

mod flight;
mod in_process;

mod faults;
mod pipeline;
mod play;
mod unreferenced;
mod waits;
