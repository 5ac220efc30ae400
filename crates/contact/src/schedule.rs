//! Contact schedules: which contacts are active on which interval of the path parameter.

use crate::contact::Contact;
use crate::error::ContactError;

/// An interval `[s_start, s_end]` of the path with its active contacts (indices into the
/// schedule's contacts).
#[derive(Clone, Debug, PartialEq)]
pub struct Phase {
    pub s_start: f64,
    pub s_end: f64,
    pub contacts: Vec<usize>,
}

/// Contiguous phases covering the path. At a boundary between phases with different contact
/// sets (a support switch) the state must satisfy both phases' constraints.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactSchedule {
    contacts: Vec<Contact>,
    phases: Vec<Phase>,
}

impl ContactSchedule {
    /// Phases must be in order, contiguous (each starts where the previous ends), non-empty,
    /// and each must name at least one contact, at most one per frame.
    pub fn new(
        contacts: Vec<Contact>,
        phases: Vec<Phase>,
    ) -> Result<ContactSchedule, ContactError> {
        if phases.is_empty() {
            return Err(ContactError::Input(
                "a contact schedule needs at least one phase".into(),
            ));
        }
        for (k, p) in phases.iter().enumerate() {
            if !(p.s_start.is_finite() && p.s_end.is_finite() && p.s_start < p.s_end) {
                return Err(ContactError::Input(format!(
                    "phase {k}: [{}, {}] is not an interval with s_start < s_end",
                    p.s_start, p.s_end
                )));
            }
            if p.contacts.is_empty() {
                return Err(ContactError::Input(format!(
                    "phase {k} on [{}, {}] has no contacts",
                    p.s_start, p.s_end
                )));
            }
            if let Some(&c) = p.contacts.iter().find(|&&c| c >= contacts.len()) {
                return Err(ContactError::Input(format!(
                    "phase {k} names contact {c}, but there are {}",
                    contacts.len()
                )));
            }
            // One contact per frame and phase: its points' forces are labelled `frame[index]`.
            for (j, &c) in p.contacts.iter().enumerate() {
                let frame = &contacts[c].frame_name;
                if p.contacts[..j]
                    .iter()
                    .any(|&d| contacts[d].frame_name == *frame)
                {
                    return Err(ContactError::Input(format!(
                        "phase {k} has two contacts on frame '{frame}': give its points in one \
                         contact"
                    )));
                }
            }
            if k > 0 {
                let prev = phases[k - 1].s_end;
                if (p.s_start - prev).abs() > 1e-9 * (1.0 + prev.abs()) {
                    return Err(ContactError::Input(format!(
                        "phase {k} starts at {} but phase {} \
                        ends at {prev}: phases must be contiguous",
                        p.s_start,
                        k - 1
                    )));
                }
            }
        }
        Ok(ContactSchedule { contacts, phases })
    }

    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    pub fn phases(&self) -> &[Phase] {
        &self.phases
    }

    pub fn s_start(&self) -> f64 {
        self.phases[0].s_start
    }

    pub fn s_end(&self) -> f64 {
        self.phases[self.phases.len() - 1].s_end
    }

    /// The phases that hold at `s`: `(left, right)`, equal except at a boundary between
    /// phases (within `tol`), where both hold. `s` outside the schedule takes the end phase.
    pub fn phases_at(&self, s: f64, tol: f64) -> (usize, usize) {
        intervals_at(
            self.phases.iter().map(|p| p.s_end),
            self.phases.len(),
            s,
            tol,
        )
    }

    /// The path parameters where the contact set changes.
    pub fn switches(&self) -> Vec<f64> {
        self.phases
            .windows(2)
            .filter(|w| !same_set(&w[0].contacts, &w[1].contacts))
            .map(|w| w[0].s_end)
            .collect()
    }

    /// An error naming the first contact off the floor (normal other than world `z`), for
    /// what needs every contact on one floor plane (the ZMP).
    pub fn require_floor(&self, what: &str) -> Result<(), ContactError> {
        match self.contacts.iter().find(|c| !c.on_floor()) {
            None => Ok(()),
            Some(c) => Err(ContactError::Input(format!(
                "{what} needs every contact on the floor (normal z), but '{}' is on a surface \
                of normal {:?}: use contact stability alone",
                c.frame_name,
                c.normal.as_slice()
            ))),
        }
    }

    /// The largest number of contact points active in one phase.
    pub fn max_points(&self) -> usize {
        self.phases
            .iter()
            .map(|p| self.points_in(p))
            .max()
            .unwrap_or(0)
    }

    /// The number of contact points active in `phase`.
    pub fn points_in(&self, phase: &Phase) -> usize {
        phase
            .contacts
            .iter()
            .map(|&c| self.contacts[c].points.len())
            .sum()
    }
}

/// For contiguous intervals given by their ends, the intervals that hold at `s`: `(k, k)`
/// inside interval `k`, `(k, k + 1)` within `tol` of the boundary between them; outside, the
/// first or last interval.
pub fn intervals_at(
    ends: impl Iterator<Item = f64>,
    count: usize,
    s: f64,
    tol: f64,
) -> (usize, usize) {
    for (k, boundary) in ends.enumerate().take(count - 1) {
        if (s - boundary).abs() <= tol {
            return (k, k + 1);
        }
        if s < boundary {
            return (k, k);
        }
    }
    (count - 1, count - 1)
}

fn same_set(a: &[usize], b: &[usize]) -> bool {
    a.len() == b.len() && a.iter().all(|x| b.contains(x))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn contact(name: &str) -> Contact {
        Contact {
            frame_name: name.into(),
            frame: 0,
            points: vec![Vector3::zeros()],
            mu: 0.8,
            f_min: 0.0,
            normal: Vector3::z(),
        }
    }

    fn phase(a: f64, b: f64, c: &[usize]) -> Phase {
        Phase {
            s_start: a,
            s_end: b,
            contacts: c.to_vec(),
        }
    }

    #[test]
    fn switches_and_phases() {
        let s = ContactSchedule::new(
            vec![contact("l"), contact("r")],
            vec![
                phase(0.0, 1.0, &[0, 1]),
                phase(1.0, 2.0, &[0]),
                phase(2.0, 3.0, &[0]),
            ],
        )
        .unwrap();
        assert_eq!(s.switches(), vec![1.0]);
        assert_eq!(s.phases_at(0.5, 1e-12), (0, 0));
        assert_eq!(s.phases_at(1.0, 1e-12), (0, 1));
        assert_eq!(s.phases_at(2.5, 1e-12), (2, 2));
        assert_eq!(s.phases_at(9.0, 1e-12), (2, 2));
    }

    #[test]
    fn bad_schedules_are_refused() {
        let c = || vec![contact("l")];
        assert!(ContactSchedule::new(c(), vec![]).is_err());
        assert!(ContactSchedule::new(c(), vec![phase(1.0, 0.0, &[0])]).is_err());
        assert!(ContactSchedule::new(c(), vec![phase(0.0, 1.0, &[])]).is_err());
        assert!(ContactSchedule::new(c(), vec![phase(0.0, 1.0, &[3])]).is_err());
        let gap = ContactSchedule::new(c(), vec![phase(0.0, 1.0, &[0]), phase(1.5, 2.0, &[0])])
            .unwrap_err();
        assert!(gap.to_string().contains("contiguous"), "{gap}");
    }
}
