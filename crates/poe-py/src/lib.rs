//! poe_py: Python bindings. Not implemented yet (see the wheel issue); nothing is exported.
