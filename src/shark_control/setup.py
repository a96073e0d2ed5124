from glob import glob

from setuptools import setup

package_name = 'shark_control'

setup(
    name=package_name,
    version='0.1.0',
    packages=[package_name],
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{package_name}']),
        (f'share/{package_name}', ['package.xml']),
        (f'share/{package_name}/config', glob('config/*.yaml')),
        (f'share/{package_name}/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Shark digital twin team',
    maintainer_email='dev@shark.example',
    description='Robotic shark controllers: gait law and barycenter stepper',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'gait_node = shark_control.gait_node:main',
            'barycenter_node = shark_control.barycenter_node:main',
            'autopilot_node = shark_control.autopilot_node:main',
        ],
    },
)
