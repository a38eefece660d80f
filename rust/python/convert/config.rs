//! The core's plain-data configs as Python classes: one macro, so that every config reads,
//! checks and freezes its fields the same way.

use pyo3::prelude::*;

/// A plain-data core config as a Python class: a `PyX { inner, frozen }` wrapper with one
/// validated getter and setter per field, a keyword constructor from the core's `Default`,
/// `__eq__`, `__repr__` and `to_dict`. A frozen copy (what a controller hands out) refuses
/// writes, so that changing it is never silently dropped.
macro_rules! py_config {
    ($(#[doc = $doc:literal])* $py:ident($core:ty) as $name:literal { $($(#[doc = $fdoc:literal])* $field:ident: $t:ty),+ $(,)? }
     $(methods { $($extra:item)* })?) => {
        $(#[doc = $doc])*
        #[pyclass(name = $name, module = "airl._core", skip_from_py_object)]
        #[derive(Clone)]
        pub struct $py {
            pub inner: $core,
            pub frozen: bool,
            /// Values given under a field's old name (`legacy_field`), for whoever reads them.
            pub deprecated: Vec<(&'static str, f32)>,
        }

        impl $py {
            pub fn new(inner: $core) -> Self {
                Self { inner, frozen: false, deprecated: Vec::new() }
            }

            /// A read-only copy: what a controller's `config` or a model's `params` gives.
            pub fn frozen(inner: $core) -> Self {
                Self { inner, frozen: true, deprecated: Vec::new() }
            }

            fn check_writable(&self, field: &str) -> PyResult<()> {
                if self.frozen {
                    return Err(pyo3::exceptions::PyAttributeError::new_err(format!(
                        "{}.{field}: this is a read-only copy of the settings in use; changing it would change nothing. Build a new {} instead",
                        $name, $name
                    )));
                }
                Ok(())
            }

            fn set_field(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
                match key {
                    $(stringify!($field) => self.inner.$field = <$t as $crate::convert::Arg>::arg(value, stringify!($field))?,)+
                    other if self.legacy_field(other, value)? => {}
                    other => {
                        return Err(pyo3::exceptions::PyTypeError::new_err(format!(
                            "{} has no field '{other}'; its fields are {}",
                            $name,
                            [$(stringify!($field)),+].join(", ")
                        )))
                    }
                }
                Ok(())
            }
        }

        paste::paste! {
            #[pymethods]
            impl $py {
                /// The defaults; any field can be given by keyword.
                #[new]
                #[pyo3(signature = (**kwargs))]
                fn py_new(kwargs: Option<&Bound<'_, pyo3::types::PyDict>>) -> PyResult<Self> {
                    let mut me = Self::new(<$core>::default());
                    if let Some(kw) = kwargs {
                        for (k, v) in kw.iter() {
                            let key: String = k.extract()?;
                            me.set_field(&key, &v)?;
                        }
                    }
                    me.inner.validate().py()?;
                    Ok(me)
                }

                $(
                    $(#[doc = $fdoc])*
                    #[getter]
                    fn $field(&self) -> <$t as $crate::convert::Field>::Out {
                        $crate::convert::Field::to_field(&self.inner.$field)
                    }

                    #[setter($field)]
                    fn [<set_ $field>](&mut self, value: &Bound<'_, PyAny>) -> PyResult<()> {
                        self.check_writable(stringify!($field))?;
                        let mut next = self.inner.clone();
                        next.$field = <$t as $crate::convert::Arg>::arg(value, stringify!($field))?;
                        next.validate().py()?;
                        self.inner = next;
                        Ok(())
                    }
                )+

                /// Every field, by name.
                fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
                    let d = pyo3::types::PyDict::new(py);
                    $(d.set_item(stringify!($field), $crate::convert::Field::to_field(&self.inner.$field))?;)+
                    Ok(d)
                }

                fn __repr__(&self) -> String {
                    format!("{:?}", self.inner)
                }

                fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
                    other.cast::<Self>().map(|o| o.borrow().inner == self.inner).unwrap_or(false)
                }

                $($($extra)*)?
            }
        }
    };
}
pub(crate) use py_config;

/// A config field's old name, kept with a `DeprecationWarning` that names its new place.
pub fn deprecated(py: Python<'_>, old: &str, new: &str) -> PyResult<()> {
    let category = py.get_type::<pyo3::exceptions::PyDeprecationWarning>();
    PyErr::warn(py, &category, &std::ffi::CString::new(format!("{old} is deprecated; {new}")).expect("no NUL"), 2)
}
