//! The variable table: the single source of truth from which value storage, access rules,
//! modelDescription.xml and the GUID are derived.

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
    Local,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    Fixed,
    Tunable,
    Continuous,
    Discrete,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start {
    Real(f64),
    Integer(i32),
    /// A calculated variable has no start value.
    RealCalculated,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Type {
    Real,
    Integer,
}

/// What an output depends on, by variable name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Depends {
    Nothing,
    On(&'static [&'static str]),
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variable {
    pub name: &'static str,
    pub value_reference: u32,
    pub description: &'static str,
    pub causality: Causality,
    pub variability: Variability,
    pub start: Start,
    pub unit: Option<&'static str>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// Outputs and state derivatives: what they depend on while stepping (for outputs, the
    /// inputs: feedthrough).
    pub output_depends: Depends,
    /// Outputs only: the inputs and exact-initial variables it depends on in initialization mode.
    pub initial_depends: Depends,
    /// State derivatives only: the name of the continuous state this is the derivative of.
    pub derivative_of: Option<&'static str>,
    /// Continuous states: the magnitude a solver scales its absolute tolerance by.
    pub nominal: Option<f64>,
}

impl Variable {
    const fn new(name: &'static str, vr: u32, causality: Causality, start: Start) -> Variable {
        let variability = match causality {
            Causality::Parameter => Variability::Fixed,
            _ => match start {
                Start::Integer(_) => Variability::Discrete,
                _ => Variability::Continuous,
            },
        };
        Variable {
            name,
            value_reference: vr,
            description: "",
            causality,
            variability,
            start,
            unit: None,
            min: None,
            max: None,
            output_depends: Depends::Nothing,
            initial_depends: Depends::Nothing,
            derivative_of: None,
            nominal: None,
        }
    }

    pub const fn real_parameter(vr: u32, name: &'static str, start: f64) -> Variable {
        Variable::new(name, vr, Causality::Parameter, Start::Real(start))
    }

    pub const fn integer_parameter(vr: u32, name: &'static str, start: i32) -> Variable {
        Variable::new(name, vr, Causality::Parameter, Start::Integer(start))
    }

    pub const fn real_input(vr: u32, name: &'static str) -> Variable {
        Variable::new(name, vr, Causality::Input, Start::Real(0.0))
    }

    pub const fn real_output(vr: u32, name: &'static str) -> Variable {
        Variable::new(name, vr, Causality::Output, Start::RealCalculated)
    }

    /// The time derivative of the continuous state `state` (a Model Exchange FMU's `der(state)`),
    /// with what it depends on while integrating (`step`: states and inputs) and at initialization.
    pub const fn real_derivative(
        vr: u32,
        name: &'static str,
        state: &'static str,
        step: &'static [&'static str],
        initial: &'static [&'static str],
    ) -> Variable {
        let mut v = Variable::new(name, vr, Causality::Local, Start::RealCalculated);
        v.derivative_of = Some(state);
        v.output_depends = Depends::On(step);
        v.initial_depends = Depends::On(initial);
        v
    }

    pub const fn nominal(mut self, nominal: f64) -> Variable {
        self.nominal = Some(nominal);
        self
    }

    pub const fn describe(mut self, description: &'static str) -> Variable {
        self.description = description;
        self
    }

    pub const fn unit(mut self, unit: &'static str) -> Variable {
        self.unit = Some(unit);
        self
    }

    pub const fn range(mut self, min: f64, max: f64) -> Variable {
        self.min = Some(min);
        self.max = Some(max);
        self
    }

    pub const fn min(mut self, min: f64) -> Variable {
        self.min = Some(min);
        self
    }

    pub const fn depends(mut self, step: Depends, initial: Depends) -> Variable {
        self.output_depends = step;
        self.initial_depends = initial;
        self
    }

    pub const fn value_type(&self) -> Type {
        match self.start {
            Start::Integer(_) => Type::Integer,
            _ => Type::Real,
        }
    }

    /// `initial` attribute as modelDescription.xml states it.
    pub const fn initial(&self) -> &'static str {
        match (self.causality, self.start) {
            (_, Start::RealCalculated) => "calculated",
            (Causality::Parameter, _) => "exact",
            _ => "",
        }
    }

    /// May fmi2SetReal/fmi2SetInteger write this variable in the given state?
    #[inline]
    pub fn settable_in(&self, state: crate::State) -> bool {
        use crate::State::*;
        match (self.causality, self.variability) {
            (Causality::Input, _) => matches!(
                state,
                Instantiated | InitializationMode | StepComplete | EventMode | ContinuousTimeMode
            ),
            (Causality::Parameter, Variability::Tunable) => {
                matches!(state, Instantiated | InitializationMode | StepComplete)
            }
            (Causality::Parameter, _) => matches!(state, Instantiated | InitializationMode),
            _ => false,
        }
    }
}

/// Per-type lookup from value reference to table entry, checked once per model.
#[derive(Debug)]
pub struct Layout {
    pub real: Vec<&'static Variable>,
    pub integer: Vec<&'static Variable>,
    /// Per value reference, what fmi2SetReal / fmi2SetInteger check, without reading the table.
    pub real_settable: Vec<Settable>,
    pub integer_settable: Vec<Settable>,
    /// Some output depends on an input while stepping: only then do new inputs make the
    /// outputs stale.
    pub feedthrough: bool,
    /// Model Exchange: the Real value references of the continuous states and of their
    /// derivatives, in the order of the state vector (the order of the derivatives in the table).
    pub states: Vec<u32>,
    pub derivatives: Vec<u32>,
    /// The first and last derivative value reference (none when `derivatives` is empty): reads
    /// of a derivative are computed on demand, and this range is the cheap test for one.
    pub derivative_range: Option<(u32, u32)>,
}

/// The states (as `State` bits) a variable may be set in, and whether it is a parameter.
#[derive(Debug, Clone, Copy)]
pub struct Settable {
    pub states: u16,
    pub parameter: bool,
}

impl Settable {
    fn of(v: &Variable) -> Settable {
        Settable {
            states: crate::State::ALL
                .iter()
                .filter(|s| v.settable_in(**s))
                .fold(0, |bits, s| bits | *s as u16),
            parameter: v.causality == Causality::Parameter,
        }
    }
}

impl Layout {
    /// Value references must be dense (0..n) and unique within each type: storage is indexed by them.
    pub fn new(table: &'static [Variable]) -> Result<Layout, String> {
        let mut layout = Layout {
            real: Vec::new(),
            integer: Vec::new(),
            real_settable: Vec::new(),
            integer_settable: Vec::new(),
            feedthrough: table.iter().any(|v| {
                v.causality == Causality::Output
                    && matches!(v.output_depends, Depends::On(list) if !list.is_empty())
            }),
            states: Vec::new(),
            derivatives: Vec::new(),
            derivative_range: None,
        };
        for t in [Type::Real, Type::Integer] {
            let mut of_type: Vec<&'static Variable> =
                table.iter().filter(|v| v.value_type() == t).collect();
            of_type.sort_by_key(|v| v.value_reference);
            for (i, v) in of_type.iter().enumerate() {
                if v.value_reference as usize != i {
                    return Err(format!(
                        "{t:?} value references must be 0..{} without gaps or repeats; `{}` has {}",
                        of_type.len(),
                        v.name,
                        v.value_reference
                    ));
                }
            }
            let settable = of_type.iter().map(|v| Settable::of(v)).collect();
            match t {
                Type::Real => (layout.real, layout.real_settable) = (of_type, settable),
                Type::Integer => (layout.integer, layout.integer_settable) = (of_type, settable),
            }
        }
        let mut names: Vec<&str> = table.iter().map(|v| v.name).collect();
        names.sort_unstable();
        if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
            return Err(format!("variable name `{}` appears twice", w[0]));
        }
        for v in table {
            for dep in [v.output_depends, v.initial_depends] {
                if let Depends::On(list) = dep
                    && let Some(missing) = list.iter().find(|n| !names.contains(n))
                {
                    return Err(format!(
                        "`{}` depends on unknown variable `{missing}`",
                        v.name
                    ));
                }
            }
        }
        for v in table {
            let Some(state_name) = v.derivative_of else {
                continue;
            };
            let state = table.iter().find(|s| s.name == state_name);
            let Some(state) = state.filter(|s| s.value_type() == Type::Real) else {
                return Err(format!(
                    "`{}` is the derivative of `{state_name}`, which is no Real variable",
                    v.name
                ));
            };
            if v.value_type() != Type::Real {
                return Err(format!("derivative `{}` must be Real", v.name));
            }
            layout.states.push(state.value_reference);
            layout.derivatives.push(v.value_reference);
        }
        if let (Some(lo), Some(hi)) = (
            layout.derivatives.iter().min(),
            layout.derivatives.iter().max(),
        ) {
            if (hi - lo) as usize + 1 != layout.derivatives.len() {
                return Err("derivative value references must be consecutive".into());
            }
            layout.derivative_range = Some((*lo, *hi));
        }
        Ok(layout)
    }

    /// True when `vr` is the Real value reference of a state derivative.
    #[inline]
    pub fn is_derivative(&self, vr: u32) -> bool {
        matches!(self.derivative_range, Some((lo, hi)) if vr >= lo && vr <= hi)
    }

    pub fn start_values(&self) -> crate::Values {
        crate::Values {
            real: self
                .real
                .iter()
                .map(|v| match v.start {
                    Start::Real(x) => x,
                    _ => 0.0,
                })
                .collect(),
            integer: self
                .integer
                .iter()
                .map(|v| match v.start {
                    Start::Integer(x) => x,
                    _ => 0,
                })
                .collect(),
        }
    }
}

/// `a` followed by `b`, at compile time: tables and name lists built from shared parts.
pub const fn concat<T: Copy, const A: usize, const B: usize, const N: usize>(
    a: [T; A],
    b: [T; B],
) -> [T; N] {
    assert!(A + B == N && N > 0);
    let first = if A > 0 { a[0] } else { b[0] };
    let mut out = [first; N];
    let mut i = 0;
    while i < N {
        out[i] = if i < A { a[i] } else { b[i - A] };
        i += 1;
    }
    out
}
