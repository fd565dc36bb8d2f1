//! Work off the UI thread: a closure on its own thread, polled by the frame loop.

use std::thread::JoinHandle;

/// A computation on its own thread whose result the UI picks up when it is done.
#[derive(Debug)]
pub struct Task<T> {
    handle: JoinHandle<T>,
}

impl<T: Send + 'static> Task<T> {
    /// Starts `f` on a new thread.
    pub fn spawn(f: impl FnOnce() -> T + Send + 'static) -> Self {
        Self {
            handle: std::thread::spawn(f),
        }
    }

    /// Whether it is done.
    pub fn is_finished(&self) -> bool {
        self.handle.is_finished()
    }

    /// Its result, waiting for it if need be; `Err(())` if its thread panicked.
    pub fn join(self) -> Result<T, ()> {
        self.handle.join().map_err(|_| ())
    }
}

/// The result of the task in `slot` once it is done (the slot is emptied): `Some(Ok(value))`, or
/// `Some(Err(()))` if its thread panicked; `None` while it runs or when there is none.
pub fn poll<T: Send + 'static>(slot: &mut Option<Task<T>>) -> Option<Result<T, ()>> {
    if !slot.as_ref().is_some_and(Task::is_finished) {
        return None;
    }
    slot.take().map(Task::join)
}
