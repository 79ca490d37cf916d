//! Reading `#[fmu(...)]` and `#[variable(...)]`, and every check that makes
//! a bad table a compile error naming the field.

use syn::meta::ParseNestedMeta;
use syn::parse::Parse;
use syn::{bracketed, Data, DeriveInput, Expr, Fields, Ident, LitInt, LitStr, Token};

#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
}

#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
}

#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// One FMI enumeration written as an identifier in the attribute.
trait Enumerated: Sized + Copy + 'static {
    const WHAT: &'static str;
    const ALL: &'static [(&'static str, Self)];
}

impl Enumerated for Causality {
    const WHAT: &'static str = "causality";
    const ALL: &'static [(&'static str, Self)] = &[
        ("parameter", Self::Parameter),
        ("calculatedParameter", Self::CalculatedParameter),
        ("input", Self::Input),
        ("output", Self::Output),
        ("local", Self::Local),
    ];
}

impl Enumerated for Variability {
    const WHAT: &'static str = "variability";
    const ALL: &'static [(&'static str, Self)] = &[
        ("constant", Self::Constant),
        ("fixed", Self::Fixed),
        ("tunable", Self::Tunable),
        ("discrete", Self::Discrete),
        ("continuous", Self::Continuous),
    ];
}

impl Enumerated for Initial {
    const WHAT: &'static str = "initial";
    const ALL: &'static [(&'static str, Self)] = &[
        ("exact", Self::Exact),
        ("approx", Self::Approx),
        ("calculated", Self::Calculated),
    ];
}

/// `key = ident` with the ident one of `E::ALL`; the error points at the
/// identifier and names the field.
fn enumerated<E: Enumerated>(meta: &ParseNestedMeta, field: &Ident) -> syn::Result<E> {
    let ident: Ident = meta.value()?.parse().map_err(|e| {
        syn::Error::new(
            e.span(),
            format!(
                "field `{field}`: {} takes an identifier, e.g. `{} = {}`",
                E::WHAT,
                E::WHAT,
                E::ALL[0].0
            ),
        )
    })?;
    let text = ident.to_string();
    E::ALL
        .iter()
        .find(|(n, _)| *n == text)
        .map(|(_, v)| *v)
        .ok_or_else(|| {
            let names: Vec<&str> = E::ALL.iter().map(|(n, _)| *n).collect();
            syn::Error::new(
                ident.span(),
                format!(
                    "field `{field}`: {} `{text}` is not one of {}",
                    E::WHAT,
                    names.join(", ")
                ),
            )
        })
}

pub struct Info {
    pub model_identifier: String,
    pub model_name: String,
    pub description: String,
    pub start_time: Option<Expr>,
    pub stop_time: Option<Expr>,
    pub step_size: Option<Expr>,
    pub tolerance: Option<Expr>,
}

pub struct Var {
    pub field: Ident,
    /// The FMI name: `name = "..."`, else the field's.
    pub name: String,
    pub vr: u32,
    pub kind: Kind,
    pub description: String,
    pub causality: Causality,
    pub variability: Option<Variability>,
    pub initial: Option<Initial>,
    pub start: Option<Expr>,
    pub unit: Option<String>,
    pub min: Option<Expr>,
    pub max: Option<Expr>,
    /// `None`: not stated; `Some([])`: stated, no input.
    pub depends_on: Option<Vec<Ident>>,
}

impl Var {
    /// Variability after the FMI 2.0 defaults.
    pub fn effective_variability(&self) -> Variability {
        self.variability
            .unwrap_or(match (self.causality, self.kind) {
                (Causality::Parameter | Causality::CalculatedParameter, _) => Variability::Fixed,
                (_, Kind::Real) => Variability::Continuous,
                _ => Variability::Discrete,
            })
    }

    /// Initial after the FMI 2.0 defaults (`None` for inputs).
    pub fn effective_initial(&self) -> Option<Initial> {
        match (self.initial, self.causality) {
            (Some(i), _) => Some(i),
            (None, Causality::Input) => None,
            (None, Causality::Parameter) => Some(Initial::Exact),
            (None, Causality::CalculatedParameter) => Some(Initial::Calculated),
            (None, _) if self.start.is_some() => Some(Initial::Exact),
            (None, _) => Some(Initial::Calculated),
        }
    }
}

fn doc_string(attrs: &[syn::Attribute]) -> String {
    let mut lines = Vec::new();
    for a in attrs {
        if a.path().is_ident("doc") {
            if let syn::Meta::NameValue(nv) = &a.meta {
                if let Expr::Lit(syn::ExprLit {
                    lit: syn::Lit::Str(s),
                    ..
                }) = &nv.value
                {
                    lines.push(s.value().trim().to_string());
                }
            }
        }
    }
    lines.retain(|l| !l.is_empty());
    lines.join(" ")
}

fn kind_of(field: &Ident, ty: &syn::Type) -> syn::Result<Kind> {
    if let syn::Type::Path(p) = ty {
        if let Some(seg) = p.path.segments.last() {
            match seg.ident.to_string().as_str() {
                "f64" => return Ok(Kind::Real),
                "i32" => return Ok(Kind::Integer),
                "bool" => return Ok(Kind::Boolean),
                _ => {}
            }
        }
    }
    Err(syn::Error::new_spanned(
        ty,
        format!(
            "field `{field}`: an FMI variable must be f64 (Real), i32 (Integer) or bool (Boolean)"
        ),
    ))
}

pub fn model_info(input: &DeriveInput) -> syn::Result<Info> {
    let mut model_identifier = None;
    let mut info = Info {
        model_identifier: String::new(),
        model_name: String::new(),
        description: doc_string(&input.attrs),
        start_time: None,
        stop_time: None,
        step_size: None,
        tolerance: None,
    };
    let mut model_name = None;
    for a in input.attrs.iter().filter(|a| a.path().is_ident("fmu")) {
        a.parse_nested_meta(|meta| {
            let key = meta
                .path
                .get_ident()
                .map(|i| i.to_string())
                .unwrap_or_default();
            match key.as_str() {
                "model_identifier" => {
                    model_identifier = Some(meta.value()?.parse::<LitStr>()?.value())
                }
                "model_name" => model_name = Some(meta.value()?.parse::<LitStr>()?.value()),
                "start_time" => info.start_time = Some(meta.value()?.parse()?),
                "stop_time" => info.stop_time = Some(meta.value()?.parse()?),
                "step_size" => info.step_size = Some(meta.value()?.parse()?),
                "tolerance" => info.tolerance = Some(meta.value()?.parse()?),
                _ => return Err(meta.error(format!("unknown #[fmu] key '{key}'"))),
            }
            Ok(())
        })?;
    }
    info.model_identifier = model_identifier.ok_or_else(|| {
        syn::Error::new_spanned(
            &input.ident,
            "#[fmu(model_identifier = \"...\")] is required",
        )
    })?;
    info.model_name = model_name.unwrap_or_else(|| info.model_identifier.clone());
    Ok(info)
}

/// The variables (declaration order) and the internal fields.
pub fn variables(input: &DeriveInput) -> syn::Result<(Vec<Var>, Vec<Ident>)> {
    let fields = match &input.data {
        Data::Struct(s) => match &s.fields {
            Fields::Named(n) => &n.named,
            _ => {
                return Err(syn::Error::new_spanned(
                    &input.ident,
                    "FmuModel needs a struct with named fields",
                ))
            }
        },
        _ => {
            return Err(syn::Error::new_spanned(
                &input.ident,
                "FmuModel needs a struct",
            ))
        }
    };
    let mut vars = Vec::new();
    let mut internal = Vec::new();
    for f in fields {
        let Some(field) = f.ident.clone() else {
            continue;
        };
        let Some(attr) = f.attrs.iter().find(|a| a.path().is_ident("variable")) else {
            internal.push(field);
            continue;
        };
        vars.push(variable(&field, &f.ty, &f.attrs, attr)?);
    }
    Ok((vars, internal))
}

fn variable(
    field: &Ident,
    ty: &syn::Type,
    attrs: &[syn::Attribute],
    attr: &syn::Attribute,
) -> syn::Result<Var> {
    let mut vr = None;
    let mut causality = None;
    let mut v = Var {
        field: field.clone(),
        name: field.to_string(),
        vr: 0,
        kind: kind_of(field, ty)?,
        description: doc_string(attrs),
        causality: Causality::Local,
        variability: None,
        initial: None,
        start: None,
        unit: None,
        min: None,
        max: None,
        depends_on: None,
    };
    attr.parse_nested_meta(|meta| {
        let key = meta
            .path
            .get_ident()
            .map(|i| i.to_string())
            .unwrap_or_default();
        match key.as_str() {
            "vr" => vr = Some(meta.value()?.parse::<LitInt>()?.base10_parse::<u32>()?),
            "name" => {
                let lit = meta.value()?.parse::<LitStr>()?;
                if lit.value().trim().is_empty() {
                    return Err(syn::Error::new(
                        lit.span(),
                        format!("field `{field}`: name must not be empty"),
                    ));
                }
                v.name = lit.value();
            }
            "causality" => causality = Some(enumerated::<Causality>(&meta, field)?),
            "variability" => v.variability = Some(enumerated::<Variability>(&meta, field)?),
            "initial" => v.initial = Some(enumerated::<Initial>(&meta, field)?),
            "start" => v.start = Some(meta.value()?.parse()?),
            "unit" => v.unit = Some(meta.value()?.parse::<LitStr>()?.value()),
            "min" => v.min = Some(meta.value()?.parse()?),
            "max" => v.max = Some(meta.value()?.parse()?),
            "depends_on" => {
                let value = meta.value()?;
                let content;
                bracketed!(content in value);
                let list = content.parse_terminated(Ident::parse, Token![,])?;
                v.depends_on = Some(list.into_iter().collect());
            }
            _ => {
                return Err(meta.error(format!("field `{field}`: unknown #[variable] key '{key}'")))
            }
        }
        Ok(())
    })?;
    let err = |m: String| syn::Error::new_spanned(attr, format!("field `{field}`: {m}"));
    let Some(vr) = vr else {
        return Err(err(
            "`vr = N` is required: the value reference is part of the FMU's published interface"
                .into(),
        ));
    };
    let Some(causality) = causality else {
        return Err(err("`causality = ...` is required (parameter, calculatedParameter, input, output or local)".into()));
    };
    v.vr = vr;
    v.causality = causality;
    check_combination(&v).map_err(err)?;
    Ok(v)
}

/// Combinations of causality, variability and initial that FMI 2.0
/// forbids (section 2.2.7).
fn check_combination(v: &Var) -> Result<(), String> {
    let causality = v.causality;
    if let Some(var) = v.variability {
        if var == Variability::Continuous && v.kind != Kind::Real {
            return Err("only Real variables can be continuous".into());
        }
        if matches!(
            causality,
            Causality::Parameter | Causality::CalculatedParameter
        ) && !matches!(var, Variability::Fixed | Variability::Tunable)
        {
            return Err("a parameter must be fixed or tunable".into());
        }
    }
    if let Some(init) = v.initial {
        if causality == Causality::Input {
            return Err("an input has no initial attribute (its start is used)".into());
        }
        if init == Initial::Calculated && v.start.is_some() {
            return Err("initial = calculated forbids a start value".into());
        }
    }
    if matches!(causality, Causality::Parameter | Causality::Input) && v.start.is_none() {
        return Err(format!(
            "a{} needs a start value",
            if causality == Causality::Input {
                "n input"
            } else {
                " parameter"
            }
        ));
    }
    match (causality, &v.depends_on) {
        (Causality::Output, None) => {
            return Err("an output must state its direct dependencies: `depends_on = [input, ...]`, or `depends_on = []` for none".into())
        }
        (Causality::Output, _) | (_, None) => {}
        (_, Some(_)) => return Err("depends_on is for outputs".into()),
    }
    if v.kind != Kind::Real && v.unit.is_some() {
        return Err("only Real variables have a unit".into());
    }
    if v.kind == Kind::Boolean && (v.min.is_some() || v.max.is_some()) {
        return Err("a Boolean has no min/max".into());
    }
    Ok(())
}

/// Checks across the variables: unique value references and names, and
/// dependencies that name inputs.
pub fn check_table(vars: &[Var]) -> syn::Result<()> {
    for (i, v) in vars.iter().enumerate() {
        if let Some(w) = vars[..i].iter().find(|w| w.vr == v.vr) {
            return Err(syn::Error::new_spanned(
                &v.field,
                format!(
                    "field `{}`: value reference {} is already the one of field `{}`",
                    v.field, v.vr, w.field
                ),
            ));
        }
        if let Some(w) = vars[..i].iter().find(|w| w.name == v.name) {
            return Err(syn::Error::new_spanned(
                &v.field,
                format!(
                    "field `{}`: FMI name \"{}\" is already the one of field `{}`",
                    v.field, v.name, w.field
                ),
            ));
        }
        for d in v.depends_on.iter().flatten() {
            if !vars
                .iter()
                .any(|w| w.field == *d && w.causality == Causality::Input)
            {
                return Err(syn::Error::new_spanned(
                    d,
                    format!(
                        "field `{}`: depends_on: `{d}` is not an input field of this model",
                        v.field
                    ),
                ));
            }
        }
    }
    Ok(())
}
