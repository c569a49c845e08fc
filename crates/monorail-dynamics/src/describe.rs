//! Read access to a built system's elements and markers, for describing the model to other
//! codes (an export of the assembled model): each element's two markers and law, each
//! marker's body, position and orientation in its body's frame.

use nalgebra::{UnitQuaternion, Vector3};

use crate::{
    BodyId, ElementId, MarkerId, MultibodySystem, UserElement, elements::ElementLaw,
    system::ElementSlot,
};

/// A marker as built: its body and its frame relative to the body's centre-of-mass frame.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerDescription {
    /// The body carrying the marker ([`BodyId::GROUND`] for the ground).
    pub body: BodyId,
    /// Origin in the body frame (centre of mass, body axes), m; ground coordinates on the ground.
    pub local_position_m: Vector3<f64>,
    /// Orientation relative to the body axes.
    pub local_orientation: UnitQuaternion<f64>,
}

impl<U: UserElement> MultibodySystem<U> {
    /// The markers `[i, j]` of an element (the load acts on the body of `j`).
    pub fn element_markers(&self, element: ElementId) -> [MarkerId; 2] {
        self.elements[element.index()]
            .markers
            .map(|m| MarkerId(u32::try_from(m).expect("invariant: < 2^32 markers")))
    }

    /// The law of a built-in element (`None` for a user element).
    pub fn element_law(&self, element: ElementId) -> Option<ElementLaw> {
        match self.elements[element.index()].slot {
            ElementSlot::Builtin(k) => Some(self.builtins[k].law()),
            ElementSlot::User(_) => None,
        }
    }

    /// Body and local frame of a marker.
    pub fn marker_description(&self, marker: MarkerId) -> MarkerDescription {
        let data = &self.markers[marker.index()];
        MarkerDescription {
            body: BodyId(u32::try_from(data.slot).expect("invariant: small slot")),
            local_position_m: data.local_position_m,
            local_orientation: data.local_orientation,
        }
    }

    /// All elements in order of addition.
    pub fn element_ids(&self) -> impl Iterator<Item = ElementId> + '_ {
        (0..self.elements.len())
            .map(|k| ElementId(u32::try_from(k).expect("invariant: < 2^32 elements")))
    }

    /// Mutable access to the user elements (to change their laws; their markers must stay).
    pub fn user_elements_mut(&mut self) -> &mut [U] {
        &mut self.users
    }
}
