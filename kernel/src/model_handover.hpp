// The C++ pinocchio::Model inside a Python pinocchio.Model object (boost.python holds it by value).
// model_handover.cpp asks boost.python's converter registry (shared with pinocchio's Python bindings
// through libboost_python) for the lvalue, with only boost.python's converter headers: the type's
// identity comes from model_type() in plant.cpp, which has Pinocchio's headers anyway.
#pragma once

#include <pinocchio/multibody/fwd.hpp>
#include <typeinfo>

struct _object;  // PyObject

namespace impk {

// The model behind ``obj`` (a pinocchio.Model); throws std::invalid_argument for anything else. The
// reference lives as long as the Python object (callers keep it alive).
const pinocchio::Model &model_from_python(_object *obj);
// typeid(pinocchio::Model) (plant.cpp)
const std::type_info &model_type();
// nq, nv of a model without Pinocchio's headers (plant.cpp)
int model_nq(const pinocchio::Model &model);
int model_nv(const pinocchio::Model &model);

}  // namespace impk
