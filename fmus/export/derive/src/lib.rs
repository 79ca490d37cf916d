//! `#[derive(FmuModel)]`: the FMI variables of a model, from its struct.
//!
//! ```ignore
//! /// A first-order lag.                       <- model description
//! #[derive(FmuModel, Clone, Serialize, Deserialize)]
//! #[fmu(model_identifier = "lag", stop_time = 1.0, step_size = 1e-3)]
//! pub struct Lag {
//!     /// Input signal                          <- variable description
//!     #[variable(causality = "input", start = 0.0, unit = "1")]
//!     pub u: f64,
//!     #[variable(causality = "parameter", variability = "fixed", start = 0.1, unit = "s", min = 1e-9)]
//!     pub tau: f64,
//!     #[variable(causality = "output")]
//!     pub y: f64,
//!     integrator: Integrator,                   <- no #[variable]: internal, Default
//! }
//! ```
//!
//! Value references are the declaration order (0, 1, ...), one counter for
//! all types. The FMI type follows the Rust type: `f64` Real, `i32` Integer,
//! `bool` Boolean. Defaults follow the FMI 2.0 table of causality,
//! variability and initial: parameters are `fixed` and `exact`, inputs carry
//! their start, outputs are `calculated` unless given a start.
//! `depends_on = "u v"` lists the inputs an output depends on directly
//! (direct feedthrough); without it an output depends on no input.

use proc_macro::TokenStream;
use proc_macro2::{Span, TokenStream as TokenStream2};
use quote::quote;
use syn::{parse_macro_input, Data, DeriveInput, Expr, Fields, Ident, LitStr};

#[proc_macro_derive(FmuModel, attributes(fmu, variable))]
pub fn derive_fmu_model(input: TokenStream) -> TokenStream {
    let input = parse_macro_input!(input as DeriveInput);
    match expand(&input) {
        Ok(ts) => ts.into(),
        Err(e) => e.to_compile_error().into(),
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Real,
    Integer,
    Boolean,
}

struct Var {
    field: Ident,
    kind: Kind,
    description: String,
    causality: String,
    variability: Option<String>,
    initial: Option<String>,
    start: Option<Expr>,
    unit: Option<String>,
    min: Option<Expr>,
    max: Option<Expr>,
    depends_on: Vec<String>,
}

fn doc_string(attrs: &[syn::Attribute]) -> String {
    let mut lines = Vec::new();
    for a in attrs {
        if a.path().is_ident("doc") {
            if let syn::Meta::NameValue(nv) = &a.meta {
                if let Expr::Lit(syn::ExprLit { lit: syn::Lit::Str(s), .. }) = &nv.value {
                    lines.push(s.value().trim().to_string());
                }
            }
        }
    }
    lines.retain(|l| !l.is_empty());
    lines.join(" ")
}

fn kind_of(ty: &syn::Type) -> syn::Result<Kind> {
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
    Err(syn::Error::new_spanned(ty, "an FMI variable must be f64 (Real), i32 (Integer) or bool (Boolean)"))
}

struct Info {
    model_identifier: Option<String>,
    model_name: Option<String>,
    start_time: Option<Expr>,
    stop_time: Option<Expr>,
    step_size: Option<Expr>,
    tolerance: Option<Expr>,
}

fn expand(input: &DeriveInput) -> syn::Result<TokenStream2> {
    let name = &input.ident;
    let mut info = Info {
        model_identifier: None,
        model_name: None,
        start_time: None,
        stop_time: None,
        step_size: None,
        tolerance: None,
    };
    for a in &input.attrs {
        if !a.path().is_ident("fmu") {
            continue;
        }
        a.parse_nested_meta(|meta| {
            let key = meta.path.get_ident().map(|i| i.to_string()).unwrap_or_default();
            match key.as_str() {
                "model_identifier" => info.model_identifier = Some(meta.value()?.parse::<LitStr>()?.value()),
                "model_name" => info.model_name = Some(meta.value()?.parse::<LitStr>()?.value()),
                "start_time" => info.start_time = Some(meta.value()?.parse()?),
                "stop_time" => info.stop_time = Some(meta.value()?.parse()?),
                "step_size" => info.step_size = Some(meta.value()?.parse()?),
                "tolerance" => info.tolerance = Some(meta.value()?.parse()?),
                _ => return Err(meta.error(format!("unknown #[fmu] key '{key}'"))),
            }
            Ok(())
        })?;
    }
    let model_identifier = info
        .model_identifier
        .ok_or_else(|| syn::Error::new(Span::call_site(), "#[fmu(model_identifier = \"...\")] is required"))?;
    let model_name = info.model_name.unwrap_or_else(|| model_identifier.clone());
    let model_description = doc_string(&input.attrs);

    let fields = match &input.data {
        Data::Struct(s) => match &s.fields {
            Fields::Named(n) => &n.named,
            _ => return Err(syn::Error::new_spanned(name, "FmuModel needs a struct with named fields")),
        },
        _ => return Err(syn::Error::new_spanned(name, "FmuModel needs a struct")),
    };

    let mut vars: Vec<Var> = Vec::new();
    let mut internal: Vec<Ident> = Vec::new();
    for f in fields {
        let ident = f.ident.clone().unwrap();
        let Some(attr) = f.attrs.iter().find(|a| a.path().is_ident("variable")) else {
            internal.push(ident);
            continue;
        };
        let mut v = Var {
            field: ident.clone(),
            kind: kind_of(&f.ty)?,
            description: doc_string(&f.attrs),
            causality: "local".into(),
            variability: None,
            initial: None,
            start: None,
            unit: None,
            min: None,
            max: None,
            depends_on: Vec::new(),
        };
        attr.parse_nested_meta(|meta| {
            let key = meta.path.get_ident().map(|i| i.to_string()).unwrap_or_default();
            match key.as_str() {
                "causality" => v.causality = meta.value()?.parse::<LitStr>()?.value(),
                "variability" => v.variability = Some(meta.value()?.parse::<LitStr>()?.value()),
                "initial" => v.initial = Some(meta.value()?.parse::<LitStr>()?.value()),
                "start" => v.start = Some(meta.value()?.parse()?),
                "unit" => v.unit = Some(meta.value()?.parse::<LitStr>()?.value()),
                "min" => v.min = Some(meta.value()?.parse()?),
                "max" => v.max = Some(meta.value()?.parse()?),
                "depends_on" => {
                    v.depends_on = meta
                        .value()?
                        .parse::<LitStr>()?
                        .value()
                        .split_whitespace()
                        .map(str::to_string)
                        .collect()
                }
                _ => return Err(meta.error(format!("unknown #[variable] key '{key}'"))),
            }
            Ok(())
        })?;
        check_combination(&v, attr)?;
        vars.push(v);
    }

    // depends_on must name inputs of this model.
    for v in &vars {
        for d in &v.depends_on {
            match vars.iter().find(|w| w.field == d.as_str()) {
                Some(w) if w.causality == "input" => {}
                _ => {
                    return Err(syn::Error::new_spanned(
                        &v.field,
                        format!("depends_on: '{d}' is not an input of this model"),
                    ))
                }
            }
        }
    }

    let specs = vars.iter().enumerate().map(|(i, v)| spec_tokens(i as u32, v, &vars));
    let start_fields = vars.iter().map(|v| {
        let f = &v.field;
        match (&v.start, v.kind) {
            (Some(e), Kind::Real) => quote! { #f: (#e) as f64 },
            (Some(e), Kind::Integer) => quote! { #f: (#e) as i32 },
            (Some(e), Kind::Boolean) => quote! { #f: #e },
            (None, _) => quote! { #f: ::core::default::Default::default() },
        }
    });
    let internal_fields = internal.iter().map(|f| quote! { #f: ::core::default::Default::default() });

    let getter = |kind: Kind, ty: TokenStream2, get: Ident, set: Ident| {
        let arms_get = vars.iter().enumerate().filter(|(_, v)| v.kind == kind).map(|(i, v)| {
            let vr = i as u32;
            let f = &v.field;
            quote! { #vr => ::core::option::Option::Some(self.#f), }
        });
        let arms_set = vars.iter().enumerate().filter(|(_, v)| v.kind == kind).map(|(i, v)| {
            let vr = i as u32;
            let f = &v.field;
            quote! { #vr => { self.#f = value; true } }
        });
        quote! {
            fn #get(&self, vr: u32) -> ::core::option::Option<#ty> {
                match vr { #(#arms_get)* _ => ::core::option::Option::None }
            }
            fn #set(&mut self, vr: u32, value: #ty) -> bool {
                #[allow(unreachable_code)]
                match vr { #(#arms_set)* _ => false }
            }
        }
    };
    let real = getter(Kind::Real, quote!(f64), Ident::new("get_real", Span::call_site()), Ident::new("set_real", Span::call_site()));
    let integer = getter(Kind::Integer, quote!(i32), Ident::new("get_integer", Span::call_site()), Ident::new("set_integer", Span::call_site()));
    let boolean = getter(Kind::Boolean, quote!(bool), Ident::new("get_boolean", Span::call_site()), Ident::new("set_boolean", Span::call_site()));

    let opt = |e: &Option<Expr>| match e {
        Some(e) => quote! { ::core::option::Option::Some((#e) as f64) },
        None => quote! { ::core::option::Option::None },
    };
    let (start_time, stop_time, step_size, tolerance) =
        (opt(&info.start_time), opt(&info.stop_time), opt(&info.step_size), opt(&info.tolerance));

    let (impl_generics, ty_generics, where_clause) = input.generics.split_for_impl();
    Ok(quote! {
        impl #impl_generics ::fmu_export::ModelVariables for #name #ty_generics #where_clause {
            const MODEL_IDENTIFIER: &'static str = #model_identifier;
            const MODEL_NAME: &'static str = #model_name;
            const DESCRIPTION: &'static str = #model_description;
            const DEFAULT_EXPERIMENT: ::fmu_export::DefaultExperiment = ::fmu_export::DefaultExperiment {
                start_time: #start_time,
                stop_time: #stop_time,
                step_size: #step_size,
                tolerance: #tolerance,
            };
            const VARIABLES: &'static [::fmu_export::VariableSpec] = &[ #(#specs),* ];

            fn start() -> Self {
                Self { #(#start_fields,)* #(#internal_fields,)* }
            }
            #real
            #integer
            #boolean
        }
    })
}

/// Reject combinations of causality, variability and initial that FMI 2.0
/// forbids (section 2.2.7), at compile time.
fn check_combination(v: &Var, attr: &syn::Attribute) -> syn::Result<()> {
    let err = |m: String| Err(syn::Error::new_spanned(attr, m));
    let causality = v.causality.as_str();
    if !["parameter", "calculatedParameter", "input", "output", "local"].contains(&causality) {
        return err(format!("causality '{causality}' is not one of parameter, calculatedParameter, input, output, local"));
    }
    if let Some(var) = &v.variability {
        if !["constant", "fixed", "tunable", "discrete", "continuous"].contains(&var.as_str()) {
            return err(format!("variability '{var}' is not one of constant, fixed, tunable, discrete, continuous"));
        }
        if var == "continuous" && v.kind != Kind::Real {
            return err("only Real variables can be continuous".into());
        }
        if matches!(causality, "parameter" | "calculatedParameter") && !matches!(var.as_str(), "fixed" | "tunable") {
            return err(format!("a {causality} must be fixed or tunable"));
        }
    }
    if let Some(init) = &v.initial {
        if !["exact", "approx", "calculated"].contains(&init.as_str()) {
            return err(format!("initial '{init}' is not one of exact, approx, calculated"));
        }
        if causality == "input" {
            return err("an input has no initial attribute (its start is used)".into());
        }
        if init == "calculated" && v.start.is_some() {
            return err("initial = calculated forbids a start value".into());
        }
    }
    if matches!(causality, "parameter" | "input") && v.start.is_none() {
        return err(format!("a {causality} needs a start value"));
    }
    if !v.depends_on.is_empty() && causality != "output" {
        return err("depends_on is for outputs".into());
    }
    if v.kind != Kind::Real && (v.unit.is_some()) {
        return err("only Real variables have a unit".into());
    }
    if v.kind == Kind::Boolean && (v.min.is_some() || v.max.is_some()) {
        return err("a Boolean has no min/max".into());
    }
    Ok(())
}

fn spec_tokens(vr: u32, v: &Var, all: &[Var]) -> TokenStream2 {
    let name = v.field.to_string();
    let description = &v.description;
    let kind = match v.kind {
        Kind::Real => quote!(::fmu_export::Kind::Real),
        Kind::Integer => quote!(::fmu_export::Kind::Integer),
        Kind::Boolean => quote!(::fmu_export::Kind::Boolean),
    };
    let causality = match v.causality.as_str() {
        "parameter" => quote!(Parameter),
        "calculatedParameter" => quote!(CalculatedParameter),
        "input" => quote!(Input),
        "output" => quote!(Output),
        _ => quote!(Local),
    };
    let variability = match v.variability.as_deref() {
        Some("constant") => quote!(Constant),
        Some("fixed") => quote!(Fixed),
        Some("tunable") => quote!(Tunable),
        Some("discrete") => quote!(Discrete),
        Some(_) => quote!(Continuous),
        None => match (v.causality.as_str(), v.kind) {
            ("parameter" | "calculatedParameter", _) => quote!(Fixed),
            (_, Kind::Real) => quote!(Continuous),
            _ => quote!(Discrete),
        },
    };
    let initial = match (v.initial.as_deref(), v.causality.as_str()) {
        (Some("exact"), _) => quote!(::core::option::Option::Some(::fmu_export::fmi2::model_description::Initial::Exact)),
        (Some("approx"), _) => quote!(::core::option::Option::Some(::fmu_export::fmi2::model_description::Initial::Approx)),
        (Some(_), _) => quote!(::core::option::Option::Some(::fmu_export::fmi2::model_description::Initial::Calculated)),
        (None, "input") => quote!(::core::option::Option::None),
        (None, "parameter") => quote!(::core::option::Option::Some(::fmu_export::fmi2::model_description::Initial::Exact)),
        (None, "calculatedParameter") => quote!(::core::option::Option::Some(::fmu_export::fmi2::model_description::Initial::Calculated)),
        (None, _) if v.start.is_some() => quote!(::core::option::Option::Some(::fmu_export::fmi2::model_description::Initial::Exact)),
        (None, _) => quote!(::core::option::Option::Some(::fmu_export::fmi2::model_description::Initial::Calculated)),
    };
    let start = match (&v.start, v.kind) {
        (Some(e), Kind::Real) => quote!(::core::option::Option::Some(::fmu_export::Value::Real((#e) as f64))),
        (Some(e), Kind::Integer) => quote!(::core::option::Option::Some(::fmu_export::Value::Integer((#e) as i32))),
        (Some(e), Kind::Boolean) => quote!(::core::option::Option::Some(::fmu_export::Value::Boolean(#e))),
        (None, _) => quote!(::core::option::Option::None),
    };
    let unit = match &v.unit {
        Some(u) => quote!(::core::option::Option::Some(#u)),
        None => quote!(::core::option::Option::None),
    };
    let bound = |e: &Option<Expr>| match e {
        Some(e) => quote!(::core::option::Option::Some((#e) as f64)),
        None => quote!(::core::option::Option::None),
    };
    let (min, max) = (bound(&v.min), bound(&v.max));
    let deps = v.depends_on.iter().map(|d| {
        let vr = all.iter().position(|w| w.field == d.as_str()).unwrap() as u32;
        quote!(#vr)
    });
    quote! {
        ::fmu_export::VariableSpec {
            name: #name,
            value_reference: #vr,
            description: #description,
            kind: #kind,
            causality: ::fmu_export::fmi2::model_description::Causality::#causality,
            variability: ::fmu_export::fmi2::model_description::Variability::#variability,
            initial: #initial,
            start: #start,
            unit: #unit,
            min: #min,
            max: #max,
            depends_on: &[ #(#deps),* ],
        }
    }
}
