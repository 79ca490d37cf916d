//! The variables an observer reads at communication points, grouped per
//! instance and type so that each instance is asked once per type, and
//! held between the step ends of slow instances (step multiple m > 1: a
//! value is new only where that instance's step ends).

use std::os::raw::c_int;

use fmi2::model_description::VariableKind;

use super::Values;
use crate::Error;

#[derive(Debug, Default, Clone)]
struct Recorded {
    real_vr: Vec<u32>,
    real: Vec<f64>,
    int_vr: Vec<u32>,
    int: Vec<i32>,
    bool_vr: Vec<u32>,
    boolean: Vec<c_int>,
    string_vr: Vec<u32>,
    string: Vec<String>,
}

#[derive(Debug, Clone, Copy)]
enum Column {
    Real(usize, usize),
    Int(usize, usize),
    Bool(usize, usize),
    Str(usize, usize),
}

/// One sampled value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Sample<'a> {
    Real(f64),
    /// Integers and Enumerations.
    Integer(i32),
    Boolean(bool),
    Text(&'a str),
}

impl Sample<'_> {
    /// As a number (Booleans 0 / 1); `None` for text.
    pub fn as_f64(self) -> Option<f64> {
        match self {
            Sample::Real(x) => Some(x),
            Sample::Integer(i) => Some(i as f64),
            Sample::Boolean(b) => Some(b as u8 as f64),
            Sample::Text(_) => None,
        }
    }
}

#[derive(Debug, Default, Clone)]
pub struct Sampler {
    per_instance: Vec<Recorded>,
    plan: Vec<Column>,
}

impl Sampler {
    pub fn new(instances: usize) -> Self {
        Self {
            per_instance: vec![Recorded::default(); instances],
            plan: Vec::new(),
        }
    }

    /// Sample variable `vr` of `instance`; its value will be
    /// [`Self::get`]`(k)` with k the number of variables added before.
    pub fn add(&mut self, instance: usize, kind: VariableKind, vr: u32) {
        let r = &mut self.per_instance[instance];
        let column = match kind {
            VariableKind::Real => {
                r.real_vr.push(vr);
                r.real.push(0.0);
                Column::Real(instance, r.real.len() - 1)
            }
            VariableKind::Integer | VariableKind::Enumeration => {
                r.int_vr.push(vr);
                r.int.push(0);
                Column::Int(instance, r.int.len() - 1)
            }
            VariableKind::Boolean => {
                r.bool_vr.push(vr);
                r.boolean.push(0);
                Column::Bool(instance, r.boolean.len() - 1)
            }
            VariableKind::String => {
                r.string_vr.push(vr);
                r.string.push(String::new());
                Column::Str(instance, r.string.len() - 1)
            }
        };
        self.plan.push(column);
    }

    pub fn len(&self) -> usize {
        self.plan.len()
    }

    pub fn is_empty(&self) -> bool {
        self.plan.is_empty()
    }

    /// Read the instances whose step ends at point `completed` (all of
    /// them at 0); with `all` false, only the slow ones (m > 1), whose
    /// values must be caught at their step end even when nothing is
    /// written then.
    pub fn refresh(
        &mut self,
        values: &mut dyn Values,
        completed: u64,
        multiples: &[u64],
        all: bool,
    ) -> Result<(), Error> {
        for (i, r) in self.per_instance.iter_mut().enumerate() {
            let m = multiples[i];
            if !completed.is_multiple_of(m) || (!all && m == 1) {
                continue;
            }
            values.get_real(i, &r.real_vr, &mut r.real)?;
            values.get_integer(i, &r.int_vr, &mut r.int)?;
            values.get_boolean(i, &r.bool_vr, &mut r.boolean)?;
            if !r.string_vr.is_empty() {
                r.string = values.get_string(i, &r.string_vr)?;
            }
        }
        Ok(())
    }

    /// The newest value of every sampled variable, in order: what
    /// [`Self::get`] gives for k = 0, 1, ..., without an index per value.
    #[inline]
    pub fn samples(&self) -> impl Iterator<Item = Sample<'_>> + '_ {
        self.plan.iter().map(|c| self.sample(*c))
    }

    #[inline(always)]
    fn sample(&self, column: Column) -> Sample<'_> {
        match column {
            Column::Real(i, j) => Sample::Real(self.per_instance[i].real[j]),
            Column::Int(i, j) => Sample::Integer(self.per_instance[i].int[j]),
            Column::Bool(i, j) => Sample::Boolean(self.per_instance[i].boolean[j] != 0),
            Column::Str(i, j) => Sample::Text(&self.per_instance[i].string[j]),
        }
    }

    /// The newest value of sampled variable `k` (always inlined: results.csv
    /// asks for every column of every row).
    #[inline(always)]
    pub fn get(&self, k: usize) -> Sample<'_> {
        self.sample(self.plan[k])
    }
}
