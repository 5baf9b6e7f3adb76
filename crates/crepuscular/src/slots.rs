//! A slot allocator with generation-checked handles: O(1) insert, lookup and removal; a
//! removed slot's generation is bumped so that a handle kept past its removal is told apart
//! from the slot's next occupant; freed slots are reused last-freed first, so the slot indices
//! stay below the peak number of live entries (the GPU object store sizes its buffers by them).
//!
//! No paper: the generational-index pattern of game engines' entity stores (slotmap, Bevy's
//! `Entity`).

/// A slot's index and its generation when the handle was made.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct Key {
    pub index: u32,
    pub generation: u32,
}

/// Why a [`Key`] found nothing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Miss {
    /// The slot was never filled.
    Never,
    /// The slot's entry was removed (and perhaps replaced) since the key was made.
    Removed,
}

struct Entry<T> {
    generation: u32,
    value: Option<T>,
}

/// Entries by slot: see the [module documentation](self).
pub(crate) struct Slots<T> {
    entries: Vec<Entry<T>>,
    free: Vec<u32>,
    live: usize,
}

impl<T> Default for Slots<T> {
    fn default() -> Self {
        Self { entries: Vec::new(), free: Vec::new(), live: 0 }
    }
}

impl<T> Slots<T> {
    /// Stores `value` in a free slot (the last freed, else a new one).
    pub fn insert(&mut self, value: T) -> Key {
        self.live += 1;
        match self.free.pop() {
            Some(index) => {
                let e = &mut self.entries[index as usize];
                e.value = Some(value);
                Key { index, generation: e.generation }
            }
            None => {
                self.entries.push(Entry { generation: 0, value: Some(value) });
                Key { index: self.entries.len() as u32 - 1, generation: 0 }
            }
        }
    }

    fn entry(&self, key: Key) -> Result<&Entry<T>, Miss> {
        let e = self.entries.get(key.index as usize).ok_or(Miss::Never)?;
        if e.generation != key.generation || e.value.is_none() {
            return Err(Miss::Removed);
        }
        Ok(e)
    }

    /// The entry of `key`.
    pub fn get(&self, key: Key) -> Result<&T, Miss> {
        self.entry(key).map(|e| e.value.as_ref().expect("checked"))
    }

    /// The entry of `key`, mutably.
    pub fn get_mut(&mut self, key: Key) -> Result<&mut T, Miss> {
        self.entry(key)?;
        Ok(self.entries[key.index as usize].value.as_mut().expect("checked"))
    }

    /// Takes the entry of `key` out; its slot's generation moves on.
    pub fn remove(&mut self, key: Key) -> Result<T, Miss> {
        self.entry(key)?;
        let e = &mut self.entries[key.index as usize];
        e.generation = e.generation.wrapping_add(1);
        self.free.push(key.index);
        self.live -= 1;
        Ok(e.value.take().expect("checked"))
    }

    /// The live entries with their slot indices, ascending.
    pub fn iter(&self) -> impl Iterator<Item = (u32, &T)> {
        self.entries.iter().enumerate().filter_map(|(i, e)| e.value.as_ref().map(|v| (i as u32, v)))
    }

    /// Number of live entries.
    pub fn len(&self) -> usize {
        self.live
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stale_keys_miss_and_slots_are_reused() {
        let mut s = Slots::default();
        let a = s.insert("a");
        let b = s.insert("b");
        assert_eq!((a.index, b.index), (0, 1));
        assert_eq!(s.remove(a), Ok("a"));
        assert_eq!(s.get(a), Err(Miss::Removed));
        assert_eq!(s.remove(a), Err(Miss::Removed));
        // The freed slot is reused with a new generation: the old key still misses.
        let c = s.insert("c");
        assert_eq!((c.index, c.generation), (0, 1));
        assert_eq!(s.get(a), Err(Miss::Removed));
        assert_eq!(s.get(c), Ok(&"c"));
        assert_eq!(s.get(Key { index: 7, generation: 0 }), Err(Miss::Never));
        assert_eq!(s.len(), 2);
        assert_eq!(s.iter().map(|(i, v)| (i, *v)).collect::<Vec<_>>(), vec![(0, "c"), (1, "b")]);
    }

    #[test]
    fn indices_stay_below_the_peak_live_count() {
        // Spawn and despawn in a sliding window of 50 live entries: no index reaches 50.
        let mut s = Slots::default();
        let mut live = std::collections::VecDeque::new();
        for k in 0..1000 {
            live.push_back(s.insert(k));
            if live.len() > 50 {
                s.remove(live.pop_front().unwrap()).unwrap();
            }
        }
        assert!(s.iter().all(|(i, _)| i < 51), "{:?}", s.iter().map(|(i, _)| i).max());
    }
}
