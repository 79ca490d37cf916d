//! `#[derive(FmuModel)]`: the FMI variables of a model, from its struct.
//!
//! ```ignore
//! /// A first-order lag.                       <- model description
//! #[derive(FmuModel, Clone, Serialize, Deserialize)]
//! #[fmu(model_identifier = "lag", stop_time = 1.0, step_size = 1e-3)]
//! pub struct Lag {
//!     /// Input signal                          <- variable description
//!     #[variable(vr = 0, causality = input, start = 0.0, unit = "1")]
//!     pub u: f64,
//!     #[variable(vr = 1, name = "T", causality = parameter, variability = fixed, start = 0.1, unit = "s", min = 1e-9)]
//!     pub tau: f64,
//!     #[variable(vr = 2, causality = output, depends_on = [])]
//!     pub y: f64,
//!     integrator: Integrator,                   <- no #[variable]: internal, Default
//! }
//! ```
//!
//! - `vr` is required: the value reference is part of the published
//!   interface of an FMU, so it is written down, never derived from the
//!   field order (reordering or adding fields renumbers nothing). Value
//!   references are unique over all types; the table is sorted by them.
//! - `name` is the FMI name when it is not the field's (`R`, `P_a`, ...).
//! - `causality`, `variability` and `initial` are identifiers of the FMI
//!   2.0 enumerations (`causality = input`), checked here: a misspelt one
//!   is a compile error at that identifier, naming the field. (Strings
//!   would read the same but suggest free text; identifiers say that the
//!   value is one of a closed set.)
//! - Every output states its direct dependencies: `depends_on = [u, v]`
//!   (fields of inputs), or `depends_on = []` for none. A forgotten list
//!   is a compile error, not a silent "no direct feedthrough".
//!
//! The FMI type follows the Rust type: `f64` Real, `i32` Integer, `bool`
//! Boolean. Defaults follow the FMI 2.0 table of causality, variability and
//! initial: parameters are `fixed` and `exact`, inputs carry their start,
//! outputs are `calculated` unless given a start.

mod parse;

use proc_macro::TokenStream;
use proc_macro2::{Span, TokenStream as TokenStream2};
use quote::quote;
use syn::{parse_macro_input, DeriveInput, Expr, Ident};

use parse::{Causality, Info, Initial, Kind, Var, Variability};

#[proc_macro_derive(FmuModel, attributes(fmu, variable))]
pub fn derive_fmu_model(input: TokenStream) -> TokenStream {
    let input = parse_macro_input!(input as DeriveInput);
    match expand(&input) {
        Ok(ts) => ts.into(),
        Err(e) => e.to_compile_error().into(),
    }
}

fn expand(input: &DeriveInput) -> syn::Result<TokenStream2> {
    let name = &input.ident;
    let info = parse::model_info(input)?;
    let (mut vars, internal) = parse::variables(input)?;
    parse::check_table(&vars)?;
    vars.sort_by_key(|v| v.vr);

    let specs = vars.iter().map(|v| spec_tokens(v, &vars));
    let start_fields = vars.iter().map(|v| {
        let f = &v.field;
        match (&v.start, v.kind) {
            (Some(e), Kind::Real) => quote! { #f: (#e) as f64 },
            (Some(e), Kind::Integer) => quote! { #f: (#e) as i32 },
            (Some(e), Kind::Boolean) => quote! { #f: #e },
            (None, _) => quote! { #f: ::core::default::Default::default() },
        }
    });
    let internal_fields = internal
        .iter()
        .map(|f| quote! { #f: ::core::default::Default::default() });

    let accessors = |kind: Kind, ty: TokenStream2, get: &str, set: &str| {
        let (get, set) = (
            Ident::new(get, Span::call_site()),
            Ident::new(set, Span::call_site()),
        );
        let of_kind: Vec<&Var> = vars.iter().filter(|v| v.kind == kind).collect();
        let arms_get = of_kind.iter().map(|v| {
            let (vr, f) = (v.vr, &v.field);
            quote! { #vr => ::core::option::Option::Some(self.#f), }
        });
        let arms_set = of_kind.iter().map(|v| {
            let (vr, f) = (v.vr, &v.field);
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
    let real = accessors(Kind::Real, quote!(f64), "get_real", "set_real");
    let computed_reals = vars
        .iter()
        .filter(|v| {
            v.kind == Kind::Real
                && matches!(
                    v.causality,
                    Causality::Output | Causality::CalculatedParameter | Causality::Local
                )
        })
        .map(|v| &v.field);
    let integer = accessors(Kind::Integer, quote!(i32), "get_integer", "set_integer");
    let boolean = accessors(Kind::Boolean, quote!(bool), "get_boolean", "set_boolean");

    let Info {
        model_identifier,
        model_name,
        description,
        start_time,
        stop_time,
        step_size,
        tolerance,
    } = info;
    let opt = |e: &Option<Expr>| match e {
        Some(e) => quote! { ::core::option::Option::Some((#e) as f64) },
        None => quote! { ::core::option::Option::None },
    };
    let (start_time, stop_time, step_size, tolerance) = (
        opt(&start_time),
        opt(&stop_time),
        opt(&step_size),
        opt(&tolerance),
    );

    let (impl_generics, ty_generics, where_clause) = input.generics.split_for_impl();
    Ok(quote! {
        impl #impl_generics ::fmu_export::ModelVariables for #name #ty_generics #where_clause {
            const MODEL_IDENTIFIER: &'static str = #model_identifier;
            const MODEL_NAME: &'static str = #model_name;
            const DESCRIPTION: &'static str = #description;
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

            // x·0 is ±0 for a finite x and NaN for an infinity or a NaN: the
            // sum is zero exactly when every term is finite (and, unlike a
            // sum of the values, cannot overflow).
            #[allow(clippy::erasing_op)]
            fn computed_reals_finite(&self) -> bool {
                let zero: f64 = 0.0 #( + 0.0 * self.#computed_reals )*;
                zero == 0.0
            }
        }
    })
}

fn spec_tokens(v: &Var, all: &[Var]) -> TokenStream2 {
    let md = quote!(::fmu_export::fmi2::model_description);
    let (name, vr, description) = (&v.name, v.vr, &v.description);
    let kind = match v.kind {
        Kind::Real => quote!(::fmu_export::Kind::Real),
        Kind::Integer => quote!(::fmu_export::Kind::Integer),
        Kind::Boolean => quote!(::fmu_export::Kind::Boolean),
    };
    let causality = match v.causality {
        Causality::Parameter => quote!(Parameter),
        Causality::CalculatedParameter => quote!(CalculatedParameter),
        Causality::Input => quote!(Input),
        Causality::Output => quote!(Output),
        Causality::Local => quote!(Local),
    };
    let variability = match v.effective_variability() {
        Variability::Constant => quote!(Constant),
        Variability::Fixed => quote!(Fixed),
        Variability::Tunable => quote!(Tunable),
        Variability::Discrete => quote!(Discrete),
        Variability::Continuous => quote!(Continuous),
    };
    let initial = match v.effective_initial() {
        None => quote!(::core::option::Option::None),
        Some(Initial::Exact) => quote!(::core::option::Option::Some(#md::Initial::Exact)),
        Some(Initial::Approx) => quote!(::core::option::Option::Some(#md::Initial::Approx)),
        Some(Initial::Calculated) => quote!(::core::option::Option::Some(#md::Initial::Calculated)),
    };
    let start = match (&v.start, v.kind) {
        (Some(e), Kind::Real) => {
            quote!(::core::option::Option::Some(::fmu_export::Value::Real((#e) as f64)))
        }
        (Some(e), Kind::Integer) => {
            quote!(::core::option::Option::Some(::fmu_export::Value::Integer((#e) as i32)))
        }
        (Some(e), Kind::Boolean) => {
            quote!(::core::option::Option::Some(::fmu_export::Value::Boolean(#e)))
        }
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
    // check_table made sure every name is an input of this table.
    let deps = v
        .depends_on
        .iter()
        .flatten()
        .filter_map(|d| all.iter().find(|w| w.field == *d))
        .map(|w| w.vr);
    quote! {
        ::fmu_export::VariableSpec {
            name: #name,
            value_reference: #vr,
            description: #description,
            kind: #kind,
            causality: #md::Causality::#causality,
            variability: #md::Variability::#variability,
            initial: #initial,
            start: #start,
            unit: #unit,
            min: #min,
            max: #max,
            depends_on: &[ #(#deps),* ],
        }
    }
}

#[cfg(test)]
mod tests;
