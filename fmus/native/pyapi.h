/*
 * pyapi.h - the part of the CPython 3.11 C API the FMI layer calls, reached through pointers.
 *
 * The FMU binary does not link libpython: it must load in a process that has none (a native
 * host) and report, through the FMI logger, when no Python installation can be found.  Python.h
 * is included for the types and struct layouts only; every function is called through the table
 * `py`, filled by dlsym() once libpython is loaded (or found in a Python host's own process).
 * Reference counting uses Py_IncRef/Py_DecRef (functions), never the header's inline macros,
 * so the binary has no undefined Py* symbol at all (tests/host checks this with nm).  The only
 * header layouts used are Py_TYPE and PyFloatObject.ob_fval (exact floats are recognised by
 * comparing their type with py.Float_Type, &PyFloat_Type taken from the runtime).
 */
#ifndef HMI_PYAPI_H
#define HMI_PYAPI_H

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#define HMI_PYAPI(X)                                                                         \
    X(int, Py_IsInitialized, (void))                                                          \
    X(void, PyConfig_InitPythonConfig, (PyConfig *))                                          \
    X(PyStatus, PyConfig_SetBytesString, (PyConfig *, wchar_t **, const char *))              \
    X(void, PyConfig_Clear, (PyConfig *))                                                     \
    X(PyStatus, Py_InitializeFromConfig, (const PyConfig *))                                  \
    X(int, PyStatus_Exception, (PyStatus))                                                    \
    X(PyThreadState *, PyEval_SaveThread, (void))                                             \
    X(PyGILState_STATE, PyGILState_Ensure, (void))                                            \
    X(void, PyGILState_Release, (PyGILState_STATE))                                           \
    X(PyThreadState *, PyGILState_GetThisThreadState, (void))                                 \
    X(const char *, Py_GetVersion, (void))                                                    \
    X(PyObject *, PyImport_ImportModule, (const char *))                                      \
    X(PyObject *, PyObject_GetAttrString, (PyObject *, const char *))                        \
    X(PyObject *, PyObject_GetAttr, (PyObject *, PyObject *))                                 \
    X(int, PyObject_SetAttr, (PyObject *, PyObject *, PyObject *))                            \
    X(PyObject *, PyObject_CallObject, (PyObject *, PyObject *))                              \
    X(PyObject *, PyTuple_New, (Py_ssize_t))                                                  \
    X(int, PyTuple_SetItem, (PyObject *, Py_ssize_t, PyObject *))                             \
    X(PyObject *, PyTuple_GetItem, (PyObject *, Py_ssize_t))                                  \
    X(Py_ssize_t, PyTuple_Size, (PyObject *))                                                 \
    X(PyObject *, PyFloat_FromDouble, (double))                                               \
    X(double, PyFloat_AsDouble, (PyObject *))                                                 \
    X(PyObject *, PyLong_FromLong, (long))                                                    \
    X(long, PyLong_AsLong, (PyObject *))                                                      \
    X(PyObject *, PyBool_FromLong, (long))                                                    \
    X(int, PyObject_IsTrue, (PyObject *))                                                     \
    X(PyObject *, PyUnicode_FromString, (const char *))                                       \
    X(const char *, PyUnicode_AsUTF8, (PyObject *))                                           \
    X(PyObject *, PyUnicode_InternFromString, (const char *))                                 \
    X(PyObject *, PyBytes_FromStringAndSize, (const char *, Py_ssize_t))                      \
    X(char *, PyBytes_AsString, (PyObject *))                                                 \
    X(Py_ssize_t, PyBytes_Size, (PyObject *))                                                 \
    X(PyObject *, PyErr_Occurred, (void))                                                     \
    X(void, PyErr_Fetch, (PyObject **, PyObject **, PyObject **))                             \
    X(void, PyErr_NormalizeException, (PyObject **, PyObject **, PyObject **))                \
    X(void, PyErr_Clear, (void))                                                              \
    X(int, PyErr_GivenExceptionMatches, (PyObject *, PyObject *))                             \
    X(PyObject *, PyObject_Str, (PyObject *))                                                 \
    X(void, Py_IncRef, (PyObject *))                                                          \
    X(void, Py_DecRef, (PyObject *))                                                          \
    X(PyObject *, PyDict_New, (void))                                                         \
    X(int, PyDict_SetItem, (PyObject *, PyObject *, PyObject *))                              \
    X(PyObject *, PyDict_GetItemString, (PyObject *, const char *))                           \
    X(PyObject *, PyDict_GetItem, (PyObject *, PyObject *))                                   \
    X(PyObject *, PySys_GetObject, (const char *))                                            \
    X(int, PyList_Insert, (PyObject *, Py_ssize_t, PyObject *))                               \
    X(int, PySequence_Contains, (PyObject *, PyObject *))

#define HMI_PYAPI_FIELD(ret, name, args) ret(*name) args;
struct hmi_pyapi {
    HMI_PYAPI(HMI_PYAPI_FIELD)
    PyObject *None;          /* &_Py_NoneStruct */
    PyTypeObject *Float_Type; /* &PyFloat_Type */
};
#undef HMI_PYAPI_FIELD

#endif
