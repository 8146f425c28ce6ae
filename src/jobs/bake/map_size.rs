//! A lightmap's size: square (`--lightmap 512`) or not (`--lightmap 512x256`).

/// A lightmap's texels across and down; square unless asked otherwise.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MapSize {
    /// Texels across (u).
    pub width: u32,
    /// Texels down (v).
    pub height: u32,
}

impl MapSize {
    /// A `size × size` map.
    pub fn square(size: u32) -> Self {
        MapSize {
            width: size,
            height: size,
        }
    }

    /// Whether width and height are equal.
    pub fn is_square(self) -> bool {
        self.width == self.height
    }

    /// Texels of the map.
    pub fn texels(self) -> u64 {
        u64::from(self.width) * u64::from(self.height)
    }

    /// `W×H`, as messages describe a map.
    pub fn dims(self) -> String {
        format!("{}×{}", self.width, self.height)
    }
}

impl From<u32> for MapSize {
    fn from(size: u32) -> Self {
        MapSize::square(size)
    }
}

/// As the command line gives it: `SIZE` for a square map, `WxH` otherwise.
impl std::fmt::Display for MapSize {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.is_square() {
            true => write!(f, "{}", self.width),
            false => write!(f, "{}x{}", self.width, self.height),
        }
    }
}

impl std::str::FromStr for MapSize {
    type Err = String;

    /// `SIZE` (a square map) or `WxH` (`512x256`), each a whole number.
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let bad = || format!("`{s}` is not SIZE or WIDTHxHEIGHT (e.g. 512 or 512x256)");
        let number = |t: &str| t.trim().parse::<u32>().map_err(|_| bad());
        match s.split_once(['x', 'X']) {
            Some((w, h)) => Ok(MapSize {
                width: number(w)?,
                height: number(h)?,
            }),
            None => number(s).map(MapSize::square),
        }
    }
}
