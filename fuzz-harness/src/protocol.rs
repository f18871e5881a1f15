//! The isolation protocol's decoder on arbitrary bytes, as a master reads a worker's replies and a
//! worker a master's requests: the first byte picks which; the rest is a stream of frames. Every
//! frame is read and decoded until the stream ends or a frame is refused; a refusal is an error
//! with a message, never a panic, and no frame allocates more than the bytes that came.

use cosim::execution::isolated::protocol::{
    ChannelError, MAX_FRAME, Reply, Request, decode, read_frame,
};

/// What the inputs reached, for the corpus replay test.
#[derive(Debug, Default, Clone, Copy)]
pub struct ProtocolReach {
    pub requests: usize,
    pub replies: usize,
    pub refused: usize,
}

pub fn run_protocol(data: &[u8], reach: &mut ProtocolReach) {
    let Some((&mode, mut rest)) = data.split_first() else {
        return;
    };
    loop {
        let before = rest.len();
        let frame = match read_frame(&mut rest) {
            Ok(frame) => frame,
            Err(ChannelError::Closed) => return,
            Err(e) => {
                assert!(!e.to_string().is_empty());
                reach.refused += 1;
                return;
            }
        };
        // Nothing beyond what arrived, and never beyond the limit.
        assert!(frame.len() <= before && frame.len() <= MAX_FRAME);
        let decoded = if mode % 2 == 0 {
            decode::<Request>(&frame).map(|_| reach.requests += 1)
        } else {
            decode::<Reply>(&frame).map(|_| reach.replies += 1)
        };
        if let Err(e) = decoded {
            assert!(!e.to_string().is_empty());
            reach.refused += 1;
            return;
        }
    }
}
