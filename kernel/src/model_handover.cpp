// model_handover.hpp: the pin.Model's lvalue from boost.python's converter registry.
#include <boost/python/converter/from_python.hpp>
#include <boost/python/converter/registry.hpp>
#include <boost/python/type_id.hpp>

#include <stdexcept>

#include "model_handover.hpp"

namespace bpc = boost::python::converter;

namespace impk {

const pinocchio::Model &model_from_python(PyObject *obj) {
  static const bpc::registration *reg = bpc::registry::query(boost::python::type_info(model_type()));
  void *p = reg != nullptr ? bpc::get_lvalue_from_python(obj, *reg) : nullptr;
  if (p == nullptr) {
    PyErr_Clear();
    throw std::invalid_argument("expected a pinocchio.Model");
  }
  return *static_cast<const pinocchio::Model *>(p);
}

}  // namespace impk
