<ServerManagerConfiguration>
  <ProxyGroup name="filters">
    <SourceProxy name="DigilapSurfaceFilter" class="vtkDigilapSurfaceFilter" label="Digilap Surface">
      <Documentation
        long_help="digilap: the digital surface of a thresholded or labelled image with its normals, measures and Laplace-Beltrami operators."
        short_help="Digital surface, Laplacian, heat diffusion and geodesic distance (digilap).">
        The boundary of the image's inside voxels as the dual (marching-cubes) mesh, one point
        per surfel in physical coordinates, with point data Normals (the chosen estimator), Mu
        (surfel measure, area units) and, on request, Laplacian (L·u, sign Δ = div ∇),
        HeatDiffusion (one implicit step from the source point, unit mass) and GeodesicDistance
        (digilap's heat method from the source point, length units). Field data KernelTime and
        LengthScale when a heat operator was built. Spacing, origin and direction are honoured.
      </Documentation>
      <InputProperty name="Input" command="SetInputConnection">
        <ProxyGroupDomain name="groups">
          <Group name="sources"/>
          <Group name="filters"/>
        </ProxyGroupDomain>
        <DataTypeDomain name="input_type">
          <DataType value="vtkImageData"/>
        </DataTypeDomain>
        <InputArrayDomain name="input_array" attribute_type="point" number_of_components="1"/>
        <Documentation>An image (vtkImageData) with a point-data array to threshold.</Documentation>
      </InputProperty>
      <StringVectorProperty name="SelectInputScalars" label="Scalars" command="SetInputArrayToProcess"
                            number_of_elements="5" element_types="0 0 0 0 2" animateable="0">
        <ArrayListDomain name="array_list" attribute_type="Scalars" input_domain_name="input_array">
          <RequiredProperties>
            <Property name="Input" function="Input"/>
          </RequiredProperties>
        </ArrayListDomain>
        <Documentation>The point array whose component 0 decides which voxels are inside.</Documentation>
      </StringVectorProperty>
      <DoubleVectorProperty name="LowerThreshold" command="SetLowerThreshold" number_of_elements="1" default_values="0.5">
        <Documentation>Inside voxels: LowerThreshold ≤ value ≤ UpperThreshold (set both to a label to select it).</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="UpperThreshold" command="SetUpperThreshold" number_of_elements="1" default_values="1e300">
        <Documentation>Upper end of the inside range (inclusive).</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="SelectLabel" command="SetSelectLabel" number_of_elements="1" default_values="0">
        <BooleanDomain name="bool"/>
        <Documentation>Select the voxels whose value is the integer Label (a label volume's segment) instead of the threshold range.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="Label" command="SetLabel" number_of_elements="1" default_values="1">
        <Documentation>The label selected when SelectLabel is on (an integer).</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="Adjacency" command="SetAdjacency" number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Interior (DGtal's default)"/>
          <Entry value="1" text="Exterior"/>
        </EnumerationDomain>
        <Documentation>How surfels connect where two inside voxels share only an edge.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="NormalEstimator" command="SetNormalEstimator" number_of_elements="1" default_values="2">
        <EnumerationDomain name="enum">
          <Entry value="0" text="Trivial (axis)"/>
          <Entry value="2" text="Integral invariant"/>
        </EnumerationDomain>
        <Documentation>The surfel normal estimator.</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="IntegralInvariantRadius" command="SetIntegralInvariantRadius" number_of_elements="1" default_values="0">
        <Documentation>Integral-invariant ball radius in physical length units (≤ 0: DGtal's 3·h^0.33).</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="Operator" command="SetOperator" number_of_elements="1" default_values="4">
        <EnumerationDomain name="enum">
          <Entry value="4" text="Heat (the paper's L_h)"/>
          <Entry value="5" text="Heat, Richardson-extrapolated"/>
          <Entry value="1" text="Cotan"/>
          <Entry value="2" text="Belkin's mesh Laplacian"/>
          <Entry value="0" text="Combinatorial"/>
        </EnumerationDomain>
        <Documentation>The operator of Laplacian and HeatDiffusion (the geodesic always uses the heat operator).</Documentation>
      </IntVectorProperty>
      <DoubleVectorProperty name="KernelTime" command="SetKernelTime" number_of_elements="1" default_values="0">
        <Documentation>Kernel time t of the heat operators in length² (≤ 0: the scale-aware default 0.1·ℓ²·(h/ℓ)^(1/3)).</Documentation>
      </DoubleVectorProperty>
      <DoubleVectorProperty name="KernelTolerance" command="SetKernelTolerance" number_of_elements="1" default_values="1e-9">
        <Documentation>Relative tolerance ε of the fast kernel sums.</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="LaplacianInput" command="SetLaplacianInput" number_of_elements="1" default_values="0">
        <EnumerationDomain name="enum">
          <Entry value="0" text="None"/>
          <Entry value="1" text="A coordinate"/>
          <Entry value="2" text="An image array"/>
        </EnumerationDomain>
        <Documentation>What the Laplacian array is computed of.</Documentation>
      </IntVectorProperty>
      <IntVectorProperty name="LaplacianCoordinate" command="SetLaplacianCoordinate" number_of_elements="1" default_values="2">
        <EnumerationDomain name="enum">
          <Entry value="0" text="x"/>
          <Entry value="1" text="y"/>
          <Entry value="2" text="z"/>
        </EnumerationDomain>
      </IntVectorProperty>
      <StringVectorProperty name="LaplacianArrayName" command="SetLaplacianArrayName" number_of_elements="1" default_values="">
        <Documentation>The input point array sampled at the surfels (LaplacianInput = an image array).</Documentation>
      </StringVectorProperty>
      <IdTypeVectorProperty name="SourcePointId" command="SetSourcePointId" number_of_elements="1" default_values="-1">
        <Documentation>The output point (surfel) the heat and the geodesic start from.</Documentation>
      </IdTypeVectorProperty>
      <IntVectorProperty name="ComputeHeatDiffusion" command="SetComputeHeatDiffusion" number_of_elements="1" default_values="0">
        <BooleanDomain name="bool"/>
      </IntVectorProperty>
      <DoubleVectorProperty name="DiffusionTime" command="SetDiffusionTime" number_of_elements="1" default_values="0">
        <Documentation>Diffusion time τ in length² (≤ 0: the kernel time t).</Documentation>
      </DoubleVectorProperty>
      <IntVectorProperty name="ComputeGeodesicDistance" command="SetComputeGeodesicDistance" number_of_elements="1" default_values="0">
        <BooleanDomain name="bool"/>
      </IntVectorProperty>
      <IntVectorProperty name="NumberOfThreads" command="SetNumberOfThreads" number_of_elements="1" default_values="0">
        <IntRangeDomain name="range" min="0" max="4096"/>
        <Documentation>digilap's worker threads (0: VTK's SMP setting).</Documentation>
      </IntVectorProperty>
      <Hints>
        <ShowInMenu category="digilap"/>
      </Hints>
    </SourceProxy>
  </ProxyGroup>
</ServerManagerConfiguration>
