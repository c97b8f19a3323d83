"""The package list; the rest of the metadata is in pyproject.toml.

``services/`` (the service processes of the design card) is installed as
``toolcog_services``, so that installing toolcog never puts a generic top-level
``services`` into a user's environment. ``toolcog_services`` at the top of the checkout is a
link to ``services/`` that lets the checkout itself (and mypy) see that name.
"""

from setuptools import find_packages, setup

setup(
    packages=[
        *find_packages(include=["toolcog", "toolcog.*"]),
        "toolcog_services",
        *(f"toolcog_services.{name}" for name in find_packages("services")),
    ],
    package_dir={"toolcog_services": "services"},
)
