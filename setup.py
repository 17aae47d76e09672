"""The one part of the build that pyproject.toml cannot say: the example configs and the
errata ship inside the package, read from where they live in the checkout.

``configs/`` becomes the subpackage ``balancecli.examples.configs`` (its folders
``...configs.zhang2018`` and so on) and ``docs/`` ``balancecli.examples.docs``, by
setuptools' ``package_dir`` mapping: the wheel carries them without a second copy in
git, and an editable install finds them in place. ``balance examples DIR`` writes them
out (balancecli/examples/__init__.py).
"""

from setuptools import find_namespace_packages, find_packages, setup

FOLDERS = {"balancecli.examples.configs": "configs", "balancecli.examples.docs": "docs"}
DATA = ["*.yaml", "*.md"]

packages = find_packages(include=["balancecli*"])
for package, folder in FOLDERS.items():
    packages += [package, *(f"{package}.{sub}" for sub in find_namespace_packages(folder))]

setup(packages=packages, package_dir=FOLDERS,
      package_data={package: DATA for package in packages if package.startswith(tuple(FOLDERS))})
