//! A fixed-capacity ring buffer (FIFO with indexed access), no allocation.

/// Up to `N` items of `T`, oldest first. `push` returns the item when full
/// (as `heapless` does).
#[derive(Clone, Copy, Debug)]
pub struct Ring<T: Copy, const N: usize> {
    buf: [T; N],
    head: usize,
    len: usize,
}

impl<T: Copy, const N: usize> Ring<T, N> {
    /// An empty ring; `fill` initialises the storage.
    pub const fn new(fill: T) -> Self {
        const { assert!(N > 0, "a ring needs a capacity") };
        Ring {
            buf: [fill; N],
            head: 0,
            len: 0,
        }
    }

    /// Number of items.
    pub const fn len(&self) -> usize {
        self.len
    }

    /// Whether there is no item.
    pub const fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Whether no item can be pushed.
    pub const fn is_full(&self) -> bool {
        self.len == N
    }

    /// The capacity `N`.
    pub const fn capacity(&self) -> usize {
        N
    }

    /// Removes every item.
    pub fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
    }

    fn slot(&self, i: usize) -> usize {
        (self.head + i) % N
    }

    /// Appends `item` as the newest; gives it back when full.
    pub fn push(&mut self, item: T) -> Result<(), T> {
        if self.len == N {
            return Err(item);
        }
        let s = self.slot(self.len);
        match self.buf.get_mut(s) {
            Some(b) => *b = item,
            None => return Err(item),
        }
        self.len += 1;
        Ok(())
    }

    /// Appends `item`, dropping the oldest item when full (returned).
    pub fn push_overwrite(&mut self, item: T) -> Option<T> {
        let dropped = if self.len == N {
            self.pop_front()
        } else {
            None
        };
        let _ = self.push(item);
        dropped
    }

    /// Removes and returns the oldest item.
    pub fn pop_front(&mut self) -> Option<T> {
        if self.len == 0 {
            return None;
        }
        let item = self.buf.get(self.head).copied();
        self.head = (self.head + 1) % N;
        self.len -= 1;
        item
    }

    /// Removes and returns the newest item.
    pub fn pop_back(&mut self) -> Option<T> {
        if self.len == 0 {
            return None;
        }
        let item = self.buf.get(self.slot(self.len - 1)).copied();
        self.len -= 1;
        item
    }

    /// Item `i` (0 = oldest).
    pub fn get(&self, i: usize) -> Option<&T> {
        if i < self.len {
            self.buf.get(self.slot(i))
        } else {
            None
        }
    }

    /// Item `i` (0 = oldest), mutable.
    pub fn get_mut(&mut self, i: usize) -> Option<&mut T> {
        if i < self.len {
            let s = self.slot(i);
            self.buf.get_mut(s)
        } else {
            None
        }
    }

    /// The newest item.
    pub fn last(&self) -> Option<&T> {
        self.len.checked_sub(1).and_then(|i| self.get(i))
    }

    /// Items oldest first.
    pub fn iter(&self) -> impl DoubleEndedIterator<Item = &T> + '_ {
        (0..self.len).filter_map(move |i| self.get(i))
    }

    /// The items from `i` on as (at most) two contiguous slices, oldest
    /// first.
    pub fn slices_from(&self, i: usize) -> (&[T], &[T]) {
        if i >= self.len {
            return (&[], &[]);
        }
        let start = self.slot(i);
        let n = self.len - i;
        let first = n.min(N - start);
        let a = self.buf.get(start..start + first).unwrap_or(&[]);
        let b = self.buf.get(..n - first).unwrap_or(&[]);
        (a, b)
    }
}

#[cfg(test)]
mod tests {
    use super::Ring;

    #[test]
    fn fifo_wraps_and_reports_full() {
        let mut r: Ring<u32, 3> = Ring::new(0);
        assert!(r.push(1).is_ok() && r.push(2).is_ok() && r.push(3).is_ok());
        assert_eq!(r.push(4), Err(4));
        assert_eq!(r.pop_front(), Some(1));
        assert!(r.push(4).is_ok());
        assert_eq!(
            r.iter().copied().collect::<heapless::Vec<u32, 3>>(),
            [2, 3, 4]
        );
        let (a, b) = r.slices_from(1);
        assert_eq!((a, b), (&[3][..], &[4][..]));
        assert_eq!(r.pop_back(), Some(4));
        assert_eq!(r.last(), Some(&3));
        assert_eq!(r.push_overwrite(5), None);
        assert_eq!(r.push_overwrite(6), Some(2));
    }
}
