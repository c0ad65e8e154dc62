#!/usr/bin/env python3
"""Validates request (and response) bodies against OpenAI's OpenAPI spec.

Usage: validate_requests.py SPEC_JSON BODY_DIR
Each BODY_DIR/*.json is {"schema": "<components.schemas name>", "body": {...}}.
Exit 0: all valid; 1: some invalid (each printed with its errors); 77: skipped (the spec or the
python module jsonschema is absent), with a message.

Validators: openapi-schema-validator's OAS31Validator with `referencing` where installed (pip),
else jsonschema's Draft 2020-12 validator with its RefResolver (Debian 12's python3-jsonschema
4.10, which scripts/setup installs). Both check the same structure; OAS31 adds OpenAPI's format
vocabulary.

The spec mixes OpenAPI 3.0's "nullable" into a 3.1 document: a schema with "nullable": true is
read as anyOf [schema, null]. Responses' InputItem is a oneOf with overlapping branches that
relies on OpenAPI's discriminator; for CreateResponse and Response, oneOf is read as anyOf
(vlm-api.md section 2).
"""
import copy
import json
import os
import sys

SKIP = 77


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    spec_path, body_dir = sys.argv[1], sys.argv[2]
    if not os.path.isfile(spec_path):
        print(f"SKIP: OpenAPI spec not found at {spec_path}")
        return SKIP
    try:
        import referencing
        import referencing.jsonschema
        from openapi_schema_validator import OAS31Validator
        backend = "openapi-schema-validator"
    except ImportError:
        try:
            import jsonschema
        except ImportError as e:
            print(f"SKIP: python module missing ({e}); apt-get install python3-jsonschema")
            return SKIP
        backend = "jsonschema Draft202012Validator"

    with open(spec_path) as f:
        spec = json.load(f)

    def fix_nullable(node):
        if isinstance(node, dict):
            for k in list(node):
                node[k] = fix_nullable(node[k])
            if node.get("nullable") is True:
                inner = {k: v for k, v in node.items() if k != "nullable"}
                return {"anyOf": [inner, {"type": "null"}]}
            return node
        if isinstance(node, list):
            return [fix_nullable(x) for x in node]
        return node

    def one_of_as_any_of(node):
        if isinstance(node, dict):
            return {("anyOf" if k == "oneOf" else k): one_of_as_any_of(v)
                    for k, v in node.items()}
        if isinstance(node, list):
            return [one_of_as_any_of(x) for x in node]
        return node

    strict = fix_nullable(copy.deepcopy(spec))
    loose = one_of_as_any_of(strict)

    def validator_for(doc, name):
        schema = {"$ref": f"urn:openai-spec#/components/schemas/{name}"}
        if backend == "openapi-schema-validator":
            resource = referencing.Resource.from_contents(
                doc, default_specification=referencing.jsonschema.DRAFT202012)
            registry = referencing.Registry().with_resource("urn:openai-spec", resource)
            return OAS31Validator(schema, registry=registry)
        resolver = jsonschema.RefResolver(base_uri="urn:openai-spec", referrer=doc,
                                          store={"urn:openai-spec": doc})
        return jsonschema.Draft202012Validator(schema, resolver=resolver)

    print(f"validator: {backend}")

    validators = {}
    counts = {}
    failures = 0
    files = sorted(f for f in os.listdir(body_dir) if f.endswith(".json"))
    if not files:
        print(f"no bodies in {body_dir}")
        return 1
    for fname in files:
        with open(os.path.join(body_dir, fname)) as f:
            doc = json.load(f)
        name = doc["schema"]
        if name not in validators:
            use_loose = name in ("CreateResponse", "Response")
            validators[name] = validator_for(loose if use_loose else strict, name)
        errors = list(validators[name].iter_errors(doc["body"]))
        ok = not errors
        counts.setdefault(name, [0, 0])[0 if ok else 1] += 1
        if not ok:
            failures += 1
            print(f"INVALID {fname} against {name}:")
            for e in errors[:5]:
                path = "/".join(str(p) for p in e.absolute_path)
                print(f"  at /{path}: {e.message[:300]}")
    for name, (good, bad) in sorted(counts.items()):
        print(f"{name}: {good} valid, {bad} invalid")
    print(f"total: {len(files)} bodies, {failures} invalid")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
