"""A Python port of the JSON Schema parser that the open-source Foxglove / Lichtblick MCAP reader
runs on every `jsonschema` channel (`packages/mcap-support/src/parseJsonSchema.ts`,
`parseJsonSchema(rootJsonSchema, rootTypeName)`), kept as strict as the original, so that a
schema the reader would reject ("Error in topic /obstacles") is rejected here too.

What the original does, and this port with it:
- the root (and every nested object) must have "type": "object"; its "properties" are walked
  with `Object.entries(schema.properties)` — a missing "properties" throws;
- a property with "oneOf" must have only numeric "const" alternatives (an enum);
- "boolean", "string" (optionally contentEncoding "base64"), "number"/"integer" and "object"
  (recursively) are fields; "array" reads `fieldSchema.items.type` without a guard — an array
  without "items" throws (a TypeError in JavaScript); items of any other type throw;
- any other type ("null", a missing type, a list of types) throws.

Only the structure is ported (the datatypes map and its field list); the base64 post-processing
of values is not needed to decide whether a schema parses.
"""


class SchemaError(Exception):
    """The reader would throw on this schema."""


def _entries(schema, type_name):
    props = schema.get("properties")
    if not isinstance(props, dict):
        # Object.entries(undefined) throws a TypeError in the original.
        raise SchemaError(f"Cannot convert undefined or null to object (properties of {type_name})")
    return props.items()


def parse_json_schema(root, root_type_name):
    """Returns the datatypes map {type name: [field dicts]} the reader builds, or raises
    SchemaError where the reader throws."""
    datatypes = {}

    def add_fields(schema, type_name, key_path):
        if not isinstance(schema, dict) or schema.get("type") != "object":
            got = schema.get("type") if isinstance(schema, dict) else schema
            raise SchemaError(f'Expected "type": "object" for schema {type_name}, got {got!r}')
        fields = []
        for name, field in _entries(schema, type_name):
            path = ".".join(key_path + [name])
            if not isinstance(field, dict):
                raise SchemaError(f"Unsupported type for {path}")
            one_of = field.get("oneOf")
            if isinstance(one_of, list):
                if all(isinstance(a, dict) and isinstance(a.get("const"), (int, float)) for a in one_of):
                    for a in one_of:
                        fields.append({"name": a.get("title"), "type": "uint32", "isConstant": True, "value": a["const"]})
                    fields.append({"name": name, "type": "uint32"})
                    continue
                raise SchemaError(f"Unsupported type for {path}: oneOf alternatives must have number values")
            kind = field.get("type")
            if kind == "boolean":
                fields.append({"name": name, "type": "bool"})
            elif kind == "string":
                enc = field.get("contentEncoding")
                if enc is None:
                    fields.append({"name": name, "type": "string"})
                elif enc == "base64":
                    fields.append({"name": name, "type": "uint8", "isArray": True})
                else:
                    raise SchemaError(f"Unsupported contentEncoding {enc!r} in {path}")
            elif kind in ("number", "integer"):
                fields.append({"name": name, "type": "float64"})
            elif kind == "object":
                nested = f"{type_name}.{name}"
                add_fields(field, nested, key_path + [name])
                fields.append({"name": name, "type": nested, "isComplex": True})
            elif kind == "array":
                items = field.get("items")
                if not isinstance(items, dict):
                    # `itemSchema.type` on undefined: a TypeError in the original.
                    raise SchemaError(f"Cannot read properties of undefined (reading 'type') at {path}")
                item_kind = items.get("type")
                if item_kind == "boolean":
                    fields.append({"name": name, "type": "bool", "isArray": True})
                elif item_kind == "string":
                    if items.get("contentEncoding") is not None:
                        raise SchemaError(f"Unsupported contentEncoding for array item {path}")
                    fields.append({"name": name, "type": "string", "isArray": True})
                elif item_kind in ("number", "integer"):
                    fields.append({"name": name, "type": "float64", "isArray": True})
                elif item_kind == "object":
                    nested = f"{type_name}.{name}"
                    add_fields(items, nested, key_path + [name])
                    fields.append({"name": name, "type": nested, "isComplex": True, "isArray": True})
                else:
                    raise SchemaError(f"Unsupported type {item_kind!r} for array item {path}")
            else:
                raise SchemaError(f"Unsupported type {kind!r} for {path}")
        datatypes[type_name] = fields

    add_fields(root, root_type_name, [])
    return datatypes
