//! A bounded queue between the receiving and the writing thread: a mutex and condition
//! variables, so a waiting side sleeps at once (a channel spins a little first).

use std::collections::VecDeque;
use std::sync::{Condvar, Mutex};

/// Queues up to `capacity` items; either side may close it.
pub(crate) struct Handoff<T> {
    state: Mutex<State<T>>,
    capacity: usize,
    ready: Condvar,
    room: Condvar,
}

struct State<T> {
    items: VecDeque<T>,
    closed: bool,
}

impl<T> Handoff<T> {
    /// An open, empty queue holding at most `capacity` items.
    pub(crate) fn new(capacity: usize) -> Handoff<T> {
        Handoff {
            state: Mutex::new(State {
                items: VecDeque::new(),
                closed: false,
            }),
            capacity,
            ready: Condvar::new(),
            room: Condvar::new(),
        }
    }

    /// Queues an item, waiting while the queue is full; false once closed.
    pub(crate) fn send(&self, item: T) -> bool {
        let Ok(mut state) = self.state.lock() else {
            return false;
        };
        while state.items.len() >= self.capacity && !state.closed {
            state = match self.room.wait(state) {
                Ok(state) => state,
                Err(_) => return false,
            };
        }
        if state.closed {
            return false;
        }
        state.items.push_back(item);
        self.ready.notify_one();
        true
    }

    /// The next item; `None` once closed and drained.
    pub(crate) fn recv(&self) -> Option<T> {
        let mut state = self.state.lock().ok()?;
        loop {
            if let Some(item) = state.items.pop_front() {
                self.room.notify_one();
                return Some(item);
            }
            if state.closed {
                return None;
            }
            state = self.ready.wait(state).ok()?;
        }
    }

    /// Refuses further items and wakes both sides; what is queued can still be received.
    pub(crate) fn close(&self) {
        if let Ok(mut state) = self.state.lock() {
            state.closed = true;
        }
        self.ready.notify_all();
        self.room.notify_all();
    }
}
