//! The cost terms as Python classes (`airl.costs`): settings objects that `Mppi(costs=[...])`
//! copies. Arguments left out keep the Rust defaults.

use pyo3::prelude::*;
use crate::errors::Py as _;
use pyo3::types::PySequence;

use numpy::ndarray::{Array, IxDyn};
use numpy::{IntoPyArray, PyArrayDyn, PyUntypedArrayMethods};

use super::convert::{floats, opt, Arg};
use super::errors::{type_error, value_error};
use airl::mppi::cost::{ClearanceCost, CostmapMemory, CostTerm, EgoMask, Footprint, ImageCost, ImageCrashCost, SpeedCost, WorldMapCost};

pub(crate) fn footprint(size: Option<&Bound<'_, PyAny>>, offset: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Footprint>> {
    match size {
        // An offset places the outline: without one it would be ignored.
        None if offset.is_some() => Err(value_error("footprint_offset", "footprint=(length, width) beside it", "no footprint")),
        None => Ok(None),
        Some(obj) => {
            let [length, width] = <[f32; 2]>::arg(obj, "footprint")?;
            Ok(Some(Footprint::new(length, width, opt(offset, "footprint_offset", 0.0)?).py()?))
        }
    }
}

fn footprint_repr(f: &Option<Footprint>) -> String {
    f.map_or("None".into(), |f| format!("({}, {}), footprint_offset={}", f.length, f.width, f.offset))
}

/// C_speed (v_d - v_x)^2 per step: `SpeedCost(desired_speed=5.0, coeff=1.8)`.
#[pyclass(name = "SpeedCost", module = "airl._core", frozen)]
pub struct PySpeedCost {
    pub inner: SpeedCost,
}

#[pymethods]
impl PySpeedCost {
    #[new]
    #[pyo3(signature = (*, desired_speed: "float | None" = None, coeff: "float | None" = None))]
    fn new(desired_speed: Option<&Bound<'_, PyAny>>, coeff: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let d = SpeedCost::default();
        let inner = SpeedCost { desired: opt(desired_speed, "desired_speed", d.desired)?, coeff: opt(coeff, "coeff", d.coeff)? };
        inner.validate().py()?;
        Ok(Self { inner })
    }
    #[getter]
    fn desired_speed(&self) -> f32 {
        self.inner.desired
    }
    #[getter]
    fn coeff(&self) -> f32 {
        self.inner.coeff
    }
    fn __repr__(&self) -> String {
        format!("SpeedCost(desired_speed={}, coeff={})", self.inner.desired, self.inner.coeff)
    }
    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }
}

/// Image mode: C_crash where a checked point (the reference point, or the car's outline with
/// `footprint=(length, width)`) lands on a costmap pixel at or above `threshold`.
#[pyclass(name = "ImageCrashCost", module = "airl._core", frozen)]
pub struct PyImageCrashCost {
    pub inner: ImageCrashCost,
}

#[pymethods]
impl PyImageCrashCost {
    #[new]
    #[pyo3(signature = (*, coeff: "float | None" = None, threshold: "float | None" = None, outside_cost: "float | None" = None,
                        sticky: "bool | None" = None, footprint: "tuple[float, float] | None" = None,
                        footprint_offset: "float | None" = None, memory: "int | None" = None, ego_mask = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        coeff: Option<&Bound<'_, PyAny>>,
        threshold: Option<&Bound<'_, PyAny>>,
        outside_cost: Option<&Bound<'_, PyAny>>,
        sticky: Option<&Bound<'_, PyAny>>,
        footprint: Option<&Bound<'_, PyAny>>,
        footprint_offset: Option<&Bound<'_, PyAny>>,
        memory: Option<&Bound<'_, PyAny>>,
        ego_mask: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let d = ImageCrashCost::default();
        let memory = match memory {
            None => d.memory,
            Some(m) => CostmapMemory::new(usize::arg(m, "memory")?),
        };
        let inner = ImageCrashCost {
            coeff: opt(coeff, "coeff", d.coeff)?,
            threshold: opt(threshold, "threshold", d.threshold)?,
            outside_cost: opt(outside_cost, "outside_cost", d.outside_cost)?,
            sticky: opt(sticky, "sticky", d.sticky)?,
            footprint: self::footprint(footprint, footprint_offset)?,
            memory,
            ego_mask: ego_mask.map(self::ego_mask).transpose()?,
        };
        inner.validate().py()?;
        Ok(Self { inner })
    }
    #[getter]
    fn coeff(&self) -> f32 {
        self.inner.coeff
    }
    #[getter]
    fn threshold(&self) -> f32 {
        self.inner.threshold
    }
    #[getter]
    fn outside_cost(&self) -> f32 {
        self.inner.outside_cost
    }
    #[getter]
    fn sticky(&self) -> bool {
        self.inner.sticky
    }
    /// `(length, width)` in metres, or None for the reference point alone.
    #[getter]
    fn footprint(&self) -> Option<(f32, f32)> {
        self.inner.footprint.map(|f| (f.length, f.width))
    }
    #[getter]
    fn footprint_offset(&self) -> f32 {
        self.inner.footprint.map_or(0.0, |f| f.offset)
    }
    #[getter]
    fn memory(&self) -> usize {
        self.inner.memory.capacity()
    }
    /// The do-not-care pixels (H, W) of bool, or None: a checked point there is free.
    #[getter]
    fn ego_mask<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArrayDyn<bool>>> {
        self.inner.ego_mask.as_ref().map(|m| Array::from_shape_vec(IxDyn(&[m.height, m.width]), m.pixels.to_vec()).expect("the mask's size").into_pyarray(py))
    }
    fn __repr__(&self) -> String {
        let i = &self.inner;
        format!(
            "ImageCrashCost(coeff={}, threshold={}, outside_cost={}, sticky={}, footprint={}, memory={}{})",
            i.coeff,
            i.threshold,
            i.outside_cost,
            if i.sticky { "True" } else { "False" },
            footprint_repr(&i.footprint),
            i.memory.capacity(),
            i.ego_mask.as_ref().map_or(String::new(), |m| format!(", ego_mask=({}, {})", m.height, m.width))
        )
    }
    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }
}

/// Image mode: `coeff` times the costmap's value under the car at every step, the mean over
/// the checked points (the reference point, or the outline with `footprint=(length, width)`);
/// a point out of view reads `outside_cost`. Linear in the costmap: the cost a learned
/// costmap is fitted to, whose gradient per pixel is `Mppi.visitation()`.
#[pyclass(name = "ImageCost", module = "airl._core", frozen)]
pub struct PyImageCost {
    pub inner: ImageCost,
}

#[pymethods]
impl PyImageCost {
    #[new]
    #[pyo3(signature = (*, coeff: "float | None" = None, outside_cost: "float | None" = None, footprint: "tuple[float, float] | None" = None,
                        footprint_offset: "float | None" = None))]
    fn new(coeff: Option<&Bound<'_, PyAny>>, outside_cost: Option<&Bound<'_, PyAny>>, footprint: Option<&Bound<'_, PyAny>>, footprint_offset: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let d = ImageCost::default();
        let inner = ImageCost {
            coeff: opt(coeff, "coeff", d.coeff)?,
            outside_cost: opt(outside_cost, "outside_cost", d.outside_cost)?,
            footprint: self::footprint(footprint, footprint_offset)?,
        };
        inner.validate().py()?;
        Ok(Self { inner })
    }
    #[getter]
    fn coeff(&self) -> f32 {
        self.inner.coeff
    }
    #[getter]
    fn outside_cost(&self) -> f32 {
        self.inner.outside_cost
    }
    #[getter]
    fn footprint(&self) -> Option<(f32, f32)> {
        self.inner.footprint.map(|f| (f.length, f.width))
    }
    #[getter]
    fn footprint_offset(&self) -> f32 {
        self.inner.footprint.map_or(0.0, |f| f.offset)
    }
    fn __repr__(&self) -> String {
        let i = &self.inner;
        format!("ImageCost(coeff={}, outside_cost={}, footprint={})", i.coeff, i.outside_cost, footprint_repr(&i.footprint))
    }
    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }
}

/// World mode: `track_coeff` times the map value per step, and C_crash where the map value at
/// the reference point (or anywhere on the `footprint` outline) reaches `threshold`.
#[pyclass(name = "WorldMapCost", module = "airl._core", frozen)]
pub struct PyWorldMapCost {
    pub inner: WorldMapCost,
}

#[pymethods]
impl PyWorldMapCost {
    #[new]
    #[pyo3(signature = (*, track_coeff: "float | None" = None, coeff: "float | None" = None, threshold: "float | None" = None,
                        sticky: "bool | None" = None, footprint: "tuple[float, float] | None" = None,
                        footprint_offset: "float | None" = None))]
    fn new(
        track_coeff: Option<&Bound<'_, PyAny>>,
        coeff: Option<&Bound<'_, PyAny>>,
        threshold: Option<&Bound<'_, PyAny>>,
        sticky: Option<&Bound<'_, PyAny>>,
        footprint: Option<&Bound<'_, PyAny>>,
        footprint_offset: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let d = WorldMapCost::default();
        let inner = WorldMapCost {
            track_coeff: opt(track_coeff, "track_coeff", d.track_coeff)?,
            coeff: opt(coeff, "coeff", d.coeff)?,
            threshold: opt(threshold, "threshold", d.threshold)?,
            sticky: opt(sticky, "sticky", d.sticky)?,
            footprint: self::footprint(footprint, footprint_offset)?,
        };
        inner.validate().py()?;
        Ok(Self { inner })
    }
    #[getter]
    fn track_coeff(&self) -> f32 {
        self.inner.track_coeff
    }
    #[getter]
    fn coeff(&self) -> f32 {
        self.inner.coeff
    }
    #[getter]
    fn threshold(&self) -> f32 {
        self.inner.threshold
    }
    #[getter]
    fn sticky(&self) -> bool {
        self.inner.sticky
    }
    #[getter]
    fn footprint(&self) -> Option<(f32, f32)> {
        self.inner.footprint.map(|f| (f.length, f.width))
    }
    #[getter]
    fn footprint_offset(&self) -> f32 {
        self.inner.footprint.map_or(0.0, |f| f.offset)
    }
    fn __repr__(&self) -> String {
        let i = &self.inner;
        format!(
            "WorldMapCost(track_coeff={}, coeff={}, threshold={}, sticky={}, footprint={})",
            i.track_coeff,
            i.coeff,
            i.threshold,
            if i.sticky { "True" } else { "False" },
            footprint_repr(&i.footprint)
        )
    }
    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }
}

/// Either mode: `weight (1 - d / reach)^2` per step at the reference point, d (m) its distance
/// on the ground from the nearest cost (a costmap pixel, or a map value, at or above
/// `threshold`), 0 beyond `reach`. Once per command the costmap goes onto a metric grid of
/// `resolution` m cells, [-extent, extent) m about the car; a cell the camera cannot see is
/// not cost. A rollout is read at every `stride`-th step, each lookup counted `stride` times.
#[pyclass(name = "ClearanceCost", module = "airl._core", frozen)]
pub struct PyClearanceCost {
    pub inner: ClearanceCost,
}

#[pymethods]
impl PyClearanceCost {
    #[new]
    #[pyo3(signature = (*, weight: "float | None" = None, reach: "float | None" = None, threshold: "float | None" = None,
                        resolution: "float | None" = None, extent: "float | None" = None, stride: "int | None" = None))]
    fn new(
        weight: Option<&Bound<'_, PyAny>>,
        reach: Option<&Bound<'_, PyAny>>,
        threshold: Option<&Bound<'_, PyAny>>,
        resolution: Option<&Bound<'_, PyAny>>,
        extent: Option<&Bound<'_, PyAny>>,
        stride: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let d = ClearanceCost::default();
        let threshold = match threshold {
            Some(t) if !t.is_none() => Some(f32::arg(t, "threshold")?),
            _ => d.threshold,
        };
        let inner = ClearanceCost::new(
            opt(weight, "weight", d.weight)?,
            opt(reach, "reach", d.reach)?,
            threshold,
            opt(resolution, "resolution", d.resolution)?,
            opt(extent, "extent", d.extent)?,
            opt(stride, "stride", d.stride)?,
        )
        .py()?;
        Ok(Self { inner })
    }
    #[getter]
    fn weight(&self) -> f32 {
        self.inner.weight
    }
    #[getter]
    fn reach(&self) -> f32 {
        self.inner.reach
    }
    /// None: 0.5 in image mode, 1.0 (the border) in world mode.
    #[getter]
    fn threshold(&self) -> Option<f32> {
        self.inner.threshold
    }
    #[getter]
    fn resolution(&self) -> f32 {
        self.inner.resolution
    }
    #[getter]
    fn extent(&self) -> f32 {
        self.inner.extent
    }
    #[getter]
    fn stride(&self) -> usize {
        self.inner.stride
    }
    fn __repr__(&self) -> String {
        let i = &self.inner;
        format!(
            "ClearanceCost(weight={}, reach={}, threshold={}, resolution={}, extent={}, stride={})",
            i.weight,
            i.reach,
            i.threshold.map_or("None".into(), |t| t.to_string()),
            i.resolution,
            i.extent,
            i.stride
        )
    }
    fn __eq__(&self, other: &Self) -> bool {
        self.inner == other.inner
    }
}

/// The one place a Python cost term becomes a Rust one: a new term adds one arm here.
pub fn cost_terms(obj: &Bound<'_, PyAny>) -> PyResult<Vec<Box<dyn CostTerm>>> {
    let Ok(seq) = obj.cast::<PySequence>() else {
        return Err(type_error("costs", "a list of cost terms (airl.costs)", obj.get_type().name()?));
    };
    let mut out: Vec<Box<dyn CostTerm>> = Vec::new();
    for (i, item) in seq.try_iter()?.enumerate() {
        let item = item?;
        if let Ok(t) = item.cast::<PySpeedCost>() {
            out.push(Box::new(t.get().inner.clone()));
        } else if let Ok(t) = item.cast::<PyImageCrashCost>() {
            out.push(Box::new(t.get().inner.clone()));
        } else if let Ok(t) = item.cast::<PyImageCost>() {
            out.push(Box::new(t.get().inner.clone()));
        } else if let Ok(t) = item.cast::<PyWorldMapCost>() {
            out.push(Box::new(t.get().inner.clone()));
        } else if let Ok(t) = item.cast::<PyClearanceCost>() {
            out.push(Box::new(t.get().inner.clone()));
        } else {
            return Err(type_error(&format!("costs[{i}]"), "SpeedCost, ImageCrashCost, ImageCost, WorldMapCost or ClearanceCost", item.get_type().name()?));
        }
    }
    Ok(out)
}

/// An (H, W) array of 0/1 or booleans: the do-not-care pixels.
fn ego_mask(obj: &Bound<'_, PyAny>) -> PyResult<EgoMask> {
    if let Ok(a) = obj.extract::<numpy::PyReadonlyArray2<'_, bool>>() {
        let (h, w) = (a.shape()[0], a.shape()[1]);
        return Ok(EgoMask::new(w, h, a.as_array().iter().copied().collect()).py()?);
    }
    // An integer mask (uint8 0/1, as OpenCV draws one) reads as its values.
    let as_float;
    let obj = match obj.cast::<numpy::PyUntypedArray>() {
        Ok(a) if matches!(numpy::PyArrayDescrMethods::kind(&a.dtype()), b'u' | b'i') => {
            as_float = obj.call_method1("astype", ("float64",))?;
            &as_float
        }
        _ => obj,
    };
    let (v, shape) = floats(obj, "ego_mask")?;
    if shape.len() != 2 {
        return Err(value_error("ego_mask", "an (H, W) array of booleans, as large as the costmap", format!("shape {shape:?}")));
    }
    if let Some(x) = v.iter().find(|x| **x != 0.0 && **x != 1.0) {
        return Err(value_error("ego_mask", "booleans (0 or 1)", x));
    }
    Ok(EgoMask::new(shape[1], shape[0], v.iter().map(|x| *x == 1.0).collect()).py()?)
}
