//! Axles and corners by name, and a value per axle or per corner (what the TOML and the
//! reports write as `{ front = .., rear = .. }` and `{ "FL": .., .. }`).

/// An axle of the car.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AxleId {
    /// The front axle.
    Front,
    /// The rear axle.
    Rear,
}

impl AxleId {
    /// Both axles, front first.
    pub const BOTH: [AxleId; 2] = [AxleId::Front, AxleId::Rear];

    /// `front` or `rear`.
    pub fn as_str(self) -> &'static str {
        match self {
            AxleId::Front => "front",
            AxleId::Rear => "rear",
        }
    }
}

impl std::fmt::Display for AxleId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// Per-axle pair of values, as the TOML writes them (`{ front = .., rear = .. }`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct PerAxle<T> {
    /// The front axle's value.
    pub front: T,
    /// The rear axle's value.
    pub rear: T,
}

impl<T: Copy> PerAxle<T> {
    /// The value of axle `id`, copied.
    pub(crate) fn get(&self, id: AxleId) -> T {
        self[id]
    }
}

impl<T> PerAxle<T> {
    /// A value per axle from `f`, front first.
    pub fn from_fn(mut f: impl FnMut(AxleId) -> T) -> PerAxle<T> {
        PerAxle {
            front: f(AxleId::Front),
            rear: f(AxleId::Rear),
        }
    }

    /// Both axles with their values, front first.
    pub fn iter(&self) -> std::array::IntoIter<(AxleId, &T), 2> {
        [(AxleId::Front, &self.front), (AxleId::Rear, &self.rear)].into_iter()
    }
}

impl<T> std::ops::Index<AxleId> for PerAxle<T> {
    type Output = T;

    fn index(&self, id: AxleId) -> &T {
        match id {
            AxleId::Front => &self.front,
            AxleId::Rear => &self.rear,
        }
    }
}

impl<T> std::ops::IndexMut<AxleId> for PerAxle<T> {
    fn index_mut(&mut self, id: AxleId) -> &mut T {
        match id {
            AxleId::Front => &mut self.front,
            AxleId::Rear => &mut self.rear,
        }
    }
}

/// A corner of the car.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum CornerId {
    /// Front left.
    Fl,
    /// Front right.
    Fr,
    /// Rear left.
    Rl,
    /// Rear right.
    Rr,
}

impl CornerId {
    /// The four corners in the order logs and reports list them.
    pub const ALL: [CornerId; 4] = [CornerId::Fl, CornerId::Fr, CornerId::Rl, CornerId::Rr];

    /// The side of the car: 0 left, 1 right (the index of per-side pairs).
    pub fn side(self) -> usize {
        match self {
            CornerId::Fl | CornerId::Rl => 0,
            CornerId::Fr | CornerId::Rr => 1,
        }
    }

    /// The axle the corner is on.
    pub fn axle(self) -> AxleId {
        match self {
            CornerId::Fl | CornerId::Fr => AxleId::Front,
            CornerId::Rl | CornerId::Rr => AxleId::Rear,
        }
    }

    /// `FL`, `FR`, `RL`, `RR`.
    pub fn as_str(self) -> &'static str {
        match self {
            CornerId::Fl => "FL",
            CornerId::Fr => "FR",
            CornerId::Rl => "RL",
            CornerId::Rr => "RR",
        }
    }

    /// The left and right corners of an axle.
    pub fn of_axle(axle: AxleId) -> [CornerId; 2] {
        match axle {
            AxleId::Front => [CornerId::Fl, CornerId::Fr],
            AxleId::Rear => [CornerId::Rl, CornerId::Rr],
        }
    }
}

/// A value per corner; serialised as `{ "FL": .., "FR": .., "RL": .., "RR": .. }`.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PerCorner<T> {
    /// Front left.
    #[serde(rename = "FL")]
    pub fl: T,
    /// Front right.
    #[serde(rename = "FR")]
    pub fr: T,
    /// Rear left.
    #[serde(rename = "RL")]
    pub rl: T,
    /// Rear right.
    #[serde(rename = "RR")]
    pub rr: T,
}

impl<T> PerCorner<T> {
    /// A value per corner from `f`, in [`CornerId::ALL`] order.
    pub fn from_fn(mut f: impl FnMut(CornerId) -> T) -> PerCorner<T> {
        PerCorner {
            fl: f(CornerId::Fl),
            fr: f(CornerId::Fr),
            rl: f(CornerId::Rl),
            rr: f(CornerId::Rr),
        }
    }

    /// Four values in [`CornerId::ALL`] order.
    pub fn from_array([fl, fr, rl, rr]: [T; 4]) -> PerCorner<T> {
        PerCorner { fl, fr, rl, rr }
    }

    /// The corners with their values, in [`CornerId::ALL`] order.
    pub fn iter(&self) -> std::array::IntoIter<(CornerId, &T), 4> {
        [
            (CornerId::Fl, &self.fl),
            (CornerId::Fr, &self.fr),
            (CornerId::Rl, &self.rl),
            (CornerId::Rr, &self.rr),
        ]
        .into_iter()
    }

    /// The values in [`CornerId::ALL`] order.
    pub fn values(&self) -> impl Iterator<Item = &T> {
        self.iter().map(|(_, value)| value)
    }
}

impl<T> std::ops::Index<CornerId> for PerCorner<T> {
    type Output = T;

    fn index(&self, id: CornerId) -> &T {
        match id {
            CornerId::Fl => &self.fl,
            CornerId::Fr => &self.fr,
            CornerId::Rl => &self.rl,
            CornerId::Rr => &self.rr,
        }
    }
}

impl<T> std::ops::IndexMut<CornerId> for PerCorner<T> {
    fn index_mut(&mut self, id: CornerId) -> &mut T {
        match id {
            CornerId::Fl => &mut self.fl,
            CornerId::Fr => &mut self.fr,
            CornerId::Rl => &mut self.rl,
            CornerId::Rr => &mut self.rr,
        }
    }
}
